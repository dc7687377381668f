// comp — deep scanline EXRs read chunk by chunk with OpenEXRCore (deep_core.h).
//
// A deep scanline chunk holds lines_per_chunk() rows: a table of sample counts (per row,
// each pixel's running total, as int32) and the samples, row by row and within a row
// channel by channel (the file's channel order), every sample of the row's pixels in
// pixel order. Both parts are stored raw or, for ZIPS and ZIP, as one zlib stream of the
// bytes split into halves and delta-coded, which exr_zip.h's ZipInflater undoes. A row's
// samples are contiguous in the DeepImage too, so each channel's run lands in one loop.
#include "deep_core.h"

#include <Imath/half.h>
#include <openexr.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <cstring>
#include <filesystem>

#include "comp/error.h"
#include "exr_zip.h"

namespace comp::detail {
namespace {

// Where one channel of the file goes: DeepSample field (-1: skipped) and stored size.
struct ChannelPlan {
    int field = -1;
    exr_pixel_type_t type = EXR_PIXEL_FLOAT;
    std::size_t bytes = 4;
};

// Per thread: libdeflate's state and one chunk's packed and unpacked bytes.
struct Scratch {
    ZipInflater inflater;
    std::vector<std::uint8_t> packed, unpacked;
};

template <class T>
void copy_run(const std::uint8_t* src, DeepSample* out, std::size_t n, int field, T convert) {
    for (std::size_t i = 0; i < n; ++i) (&out[i].r)[field] = convert(src, i);
}

// n values of one channel, stored as `type`, into field `field` of out[0..n).
void scatter(const std::uint8_t* src, exr_pixel_type_t type, DeepSample* out, std::size_t n, int field) {
    if (type == EXR_PIXEL_HALF)
        copy_run(src, out, n, field, [](const std::uint8_t* p, std::size_t i) {
            std::uint16_t h;
            std::memcpy(&h, p + 2 * i, 2);
            return imath_half_to_float(h);
        });
    else if (type == EXR_PIXEL_FLOAT)
        copy_run(src, out, n, field, [](const std::uint8_t* p, std::size_t i) {
            float f;
            std::memcpy(&f, p + 4 * i, 4);
            return f;
        });
    else
        copy_run(src, out, n, field, [](const std::uint8_t* p, std::size_t i) {
            std::uint32_t u;
            std::memcpy(&u, p + 4 * i, 4);
            return float(u);
        });
}

}  // namespace

struct CoreDeepReader::State {
    std::string path;
    exr_context_t ctx = nullptr;
    exr_compression_t compression = EXR_COMPRESSION_NONE;
    Box data;
    int lines = 1;                         // rows per chunk
    std::uint64_t file_size = 0;
    std::vector<ChannelPlan> channels;     // in the file's order
    std::size_t bytes_per_sample = 0;
    std::vector<exr_chunk_info_t> chunks;  // read at open
    tbb::enumerable_thread_specific<Scratch> scratch;

    ~State() {
        if (ctx) exr_finish(&ctx);
    }
    [[noreturn]] void fail(const std::string& what, exr_result_t rv) const {
        throw IoError(path, "cannot read deep EXR: " + what + ": " + exr_get_default_error_message(rv));
    }
    [[noreturn]] void corrupt(int chunk, const std::string& what) const {
        throw IoError(path, "the deep EXR's chunk " + std::to_string(chunk) + " is corrupt: " + what);
    }
    // `packed` bytes of a part stored raw or compressed into exactly `size` bytes at `out`.
    void unpack(Scratch& s, int chunk, const std::uint8_t* packed, std::size_t packed_size, std::uint8_t* out,
                std::size_t size) const {
        if (size == 0) return;
        if (packed_size == size) std::memcpy(out, packed, size);  // stored raw (as NONE, or when zlib did not help)
        else if (compression == EXR_COMPRESSION_NONE || !s.inflater.inflate(packed, packed_size, out, size))
            corrupt(chunk, "its data do not unpack to the " + std::to_string(size) + " bytes it declares");
    }
    void read_chunk_counts(Scratch& s, int chunk, std::uint32_t* counts);
    void read_chunk_samples(Scratch& s, int chunk, DeepImage& d);
};

CoreDeepReader::CoreDeepReader(std::unique_ptr<State> s) : s_(std::move(s)) {}
CoreDeepReader::~CoreDeepReader() = default;
int CoreDeepReader::lines_per_chunk() const { return s_->lines; }

std::unique_ptr<CoreDeepReader> CoreDeepReader::open(const std::string& path, const Box& data,
                                                     const std::array<std::string, 6>& names) {
    auto s = std::make_unique<State>();
    s->path = path;
    s->data = data;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {};  // reported by fail()
    if (exr_start_read(&s->ctx, path.c_str(), &init) != EXR_ERR_SUCCESS) return nullptr;  // the C++ API says why
    exr_storage_t storage{};
    const exr_attr_chlist_t* list = nullptr;
    int32_t chunk_count = 0;
    if (exr_get_storage(s->ctx, 0, &storage) != EXR_ERR_SUCCESS || storage != EXR_STORAGE_DEEP_SCANLINE ||
        exr_get_compression(s->ctx, 0, &s->compression) != EXR_ERR_SUCCESS ||
        exr_get_scanlines_per_chunk(s->ctx, 0, &s->lines) != EXR_ERR_SUCCESS ||
        exr_get_chunk_count(s->ctx, 0, &chunk_count) != EXR_ERR_SUCCESS ||
        exr_get_channels(s->ctx, 0, &list) != EXR_ERR_SUCCESS || !list)
        return nullptr;
    const bool zip = s->compression == EXR_COMPRESSION_ZIPS || s->compression == EXR_COMPRESSION_ZIP;
    if ((!zip && s->compression != EXR_COMPRESSION_NONE) || s->lines < 1 ||
        std::int64_t(chunk_count) != (std::int64_t(data.height()) + s->lines - 1) / s->lines)
        return nullptr;
    for (int c = 0; c < list->num_channels; ++c) {
        const exr_attr_chlist_entry_t& e = list->entries[c];
        if (e.x_sampling != 1 || e.y_sampling != 1) return nullptr;
        ChannelPlan plan{-1, e.pixel_type, e.pixel_type == EXR_PIXEL_HALF ? 2u : 4u};
        for (int f = 0; f < 6; ++f)
            if (names[std::size_t(f)] == e.name.str) plan.field = f;
        s->bytes_per_sample += plan.bytes;
        s->channels.push_back(plan);
    }
    std::error_code ec;
    s->file_size = std::filesystem::file_size(path, ec);
    s->chunks.resize(std::size_t(chunk_count));
    for (int i = 0; i < chunk_count; ++i) {
        exr_chunk_info_t& c = s->chunks[std::size_t(i)];
        const exr_result_t rv = exr_read_scanline_chunk_info(s->ctx, 0, data.y0 + i * s->lines, &c);
        if (rv != EXR_ERR_SUCCESS) s->fail("chunk " + std::to_string(i), rv);
        if (c.packed_size > s->file_size || c.sample_count_table_size > s->file_size)
            s->corrupt(i, "it declares more bytes than the file holds");
    }
    return std::unique_ptr<CoreDeepReader>(new CoreDeepReader(std::move(s)));
}

// One chunk's count table, running totals per row turned into counts, checked against
// the size the chunk declares for its samples.
void CoreDeepReader::State::read_chunk_counts(Scratch& s, int chunk, std::uint32_t* counts) {
    const exr_chunk_info_t& c = chunks[std::size_t(chunk)];
    const std::size_t w = std::size_t(data.width()), n = w * std::size_t(c.height);
    s.packed.resize(c.sample_count_table_size);
    if (c.sample_count_table_size) {
        const exr_result_t rv = exr_read_deep_chunk(ctx, 0, &c, nullptr, s.packed.data());
        if (rv != EXR_ERR_SUCCESS) fail("the sample counts of chunk " + std::to_string(chunk), rv);
    }
    unpack(s, chunk, s.packed.data(), s.packed.size(), reinterpret_cast<std::uint8_t*>(counts), n * 4);
    std::uint64_t total = 0;
    for (std::size_t row = 0; row < std::size_t(c.height); ++row) {
        std::uint32_t* r = counts + row * w;
        std::uint32_t before = 0;
        for (std::size_t x = 0; x < w; ++x) {
            const std::uint32_t running = r[x];
            if (running < before || running > (1u << 31)) corrupt(chunk, "its sample counts are not running totals");
            r[x] = running - before;
            before = running;
        }
        total += before;
    }
    if (total * bytes_per_sample != c.unpacked_size)
        corrupt(chunk, std::to_string(total) + " samples of " + std::to_string(bytes_per_sample) + " bytes, but " +
                           std::to_string(c.unpacked_size) + " bytes of samples");
}

void CoreDeepReader::read_counts(PageVector<std::uint32_t>& counts) {
    State& st = *s_;
    const std::size_t w = std::size_t(st.data.width());
    counts.resize(w * std::size_t(st.data.height()));
    tbb::parallel_for(tbb::blocked_range<int>(0, int(st.chunks.size()), 8), [&](const tbb::blocked_range<int>& r) {
        Scratch& s = st.scratch.local();
        for (int i = r.begin(); i != r.end(); ++i)
            st.read_chunk_counts(s, i, counts.data() + std::size_t(i) * std::size_t(st.lines) * w);
    });
}

// One chunk's samples into d (whose rows hold the chunk's, with the counts read at open).
void CoreDeepReader::State::read_chunk_samples(Scratch& s, int chunk, DeepImage& d) {
    const exr_chunk_info_t& c = chunks[std::size_t(chunk)];
    const std::size_t first = d.index(data.x0, c.start_y), w = std::size_t(data.width());
    const std::uint64_t s0 = d.offset(first), s1 = d.offset(first + w * std::size_t(c.height));
    if ((s1 - s0) * bytes_per_sample != c.unpacked_size)
        throw IoError(path, "the deep EXR's sample counts changed while it was read");
    if (s1 == s0) return;
    s.packed.resize(c.packed_size);
    const exr_result_t rv = exr_read_deep_chunk(ctx, 0, &c, s.packed.data(), nullptr);
    if (rv != EXR_ERR_SUCCESS) fail("the samples of chunk " + std::to_string(chunk), rv);
    s.unpacked.resize(c.unpacked_size);
    unpack(s, chunk, s.packed.data(), s.packed.size(), s.unpacked.data(), s.unpacked.size());
    const std::uint8_t* src = s.unpacked.data();
    for (int row = 0; row < c.height; ++row) {
        const std::size_t p = first + std::size_t(row) * w;
        const std::size_t n = std::size_t(d.offset(p + w) - d.offset(p));
        DeepSample* out = d.samples(p);
        for (const ChannelPlan& ch : channels) {
            if (ch.field >= 0) scatter(src, ch.type, out, n, ch.field);
            src += n * ch.bytes;
        }
    }
}

void CoreDeepReader::read_samples(DeepImage& d) {
    State& st = *s_;
    const int c0 = (d.data().y0 - st.data.y0) / st.lines, c1 = (d.data().y1 - st.data.y0 + st.lines - 1) / st.lines;
    tbb::parallel_for(tbb::blocked_range<int>(c0, c1, 1), [&](const tbb::blocked_range<int>& r) {
        Scratch& s = st.scratch.local();
        for (int i = r.begin(); i != r.end(); ++i) st.read_chunk_samples(s, i, d);
    });
}

}  // namespace comp::detail

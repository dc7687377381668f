// comp — deep OpenEXR files (comp/deep.h: read_deep, write_deep) with OpenEXR's own deep
// API: OpenEXRCore's chunk calls for deep scanline parts stored raw, ZIPS or ZIP
// (deep_core.h), the C++ API for the others (RLE, tiles). Sample counts are read first and
// the total held to the memory budget; then the samples are read band by band straight
// into the DeepImage's one flat array (through the C++ API, by per-pixel pointers for one
// band of rows only).
#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfDeepFrameBuffer.h>
#include <ImfDeepScanLineInputPart.h>
#include <ImfDeepScanLineOutputFile.h>
#include <ImfDeepTiledInputPart.h>
#include <ImfHeader.h>
#include <ImfStdIO.h>
#include <ImfMultiPartInputFile.h>
#include <ImfPartType.h>
#include <ImfThreading.h>
#include <Imath/half.h>
#include <openexr.h>

#include <algorithm>
#include <array>
#include <memory>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>

#include "atomic_file.h"
#include "comp/deep.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "deep_core.h"
#include "exr_io.h"
#include "exr_stream.h"
#include "pages.h"

namespace comp {
namespace {

constexpr int rows_per_band = 64;  // scanline rows read or written at a time

// The six channels of a sample, in DeepSample's order.
constexpr const char* sample_channels[6] = {"R", "G", "B", "A", "Z", "ZBack"};

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The file's channel for each of DeepSample's six fields (empty: absent), by the names
// the flat path reads (exr::channel_role) plus ZBack.
std::array<std::string, 6> channel_names(const Imf::ChannelList& channels) {
    std::array<std::string, 6> names;
    for (auto it = channels.begin(); it != channels.end(); ++it) {
        const std::string name = it.name();
        int field = -1;
        switch (exr::channel_role(name)) {
            case exr::Role::R: field = 0; break;
            case exr::Role::G: field = 1; break;
            case exr::Role::B: field = 2; break;
            case exr::Role::A: field = 3; break;
            case exr::Role::Z: field = 4; break;
            default: field = lower(name) == "zback" ? 5 : -1;
        }
        if (field >= 0 && names[std::size_t(field)].empty()) names[std::size_t(field)] = name;
    }
    return names;
}

Box box_of(const Imath::Box2i& b) { return Box{b.min.x, b.min.y, b.max.x + 1, b.max.y + 1}; }

// OpenEXR addresses slices by absolute (x, y): base + x * xStride + y * yStride.
char* origin(const void* first, const Box& rows, std::size_t xstride) {
    const std::intptr_t p = reinterpret_cast<std::intptr_t>(first) - std::intptr_t(rows.x0) * std::intptr_t(xstride) -
                            std::intptr_t(rows.y0) * std::intptr_t(xstride) * rows.width();
    return reinterpret_cast<char*>(p);
}

// Per-pixel pointers for one band of rows: pointers[c][i] is pixel i's first value of field c.
struct BandPointers {
    std::vector<char*> fields[6];

    void point(DeepImage& d, const Box& rows) {
        const std::size_t first = d.index(rows.x0, rows.y0), n = std::size_t(rows.area());
        for (auto& f : fields) f.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            DeepSample* s = d.samples(first + i);
            for (int c = 0; c < 6; ++c) fields[c][i] = reinterpret_cast<char*>(&s->r + c);
        }
    }
};

std::uint64_t file_size_of(const std::string& path) {
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    return ec ? 0 : std::uint64_t(size);
}

// Before OpenEXR's C++ API opens the file, the header is held to the file's size: every
// chunk has an 8-byte entry in the offset table (OpenEXR would allocate the table the
// header claims), and every pixel a 4-byte sample count stored in a chunk at no better
// than the compression's best ratio (comp would allocate and read the counts the window
// claims: a 600-byte file declaring one 8192 x 8192 tile cost 256 MB and 29 s in deep_fuzz
// before its missing tile failed).
void check_declared_pixels(const std::string& path) {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {};  // the C++ API reports it
    exr_context_t ctx = nullptr;
    int32_t chunks = 0;
    exr_attr_box2i_t window{};
    exr_compression_t compression = EXR_COMPRESSION_NONE;
    bool known = false, sized = false;
    if (exr_start_read(&ctx, path.c_str(), &init) == EXR_ERR_SUCCESS) {
        known = exr_get_chunk_count(ctx, 0, &chunks) == EXR_ERR_SUCCESS;
        sized = exr_get_data_window(ctx, 0, &window) == EXR_ERR_SUCCESS &&
                exr_get_compression(ctx, 0, &compression) == EXR_ERR_SUCCESS;
    } else {
        // A header OpenEXRCore refuses (a deep part without chunkCount) that the C++ API
        // still opens: its window and compression from the C++ header alone, which reads no
        // part (opening the part sizes its buffers by the window: a 805306374-pixel-wide one
        // asked for 2^64 - 1 GiB in deep_fuzz). Attribute sizes were checked before.
        try {
            Imf::StdIFStream in(path.c_str());
            char magic_version[8];
            in.read(magic_version, 8);
            int version = 0;
            std::memcpy(&version, magic_version + 4, 4);
            Imf::Header h;
            h.readFrom(in, version);
            const Imath::Box2i& dw = h.dataWindow();
            window = {{dw.min.x, dw.min.y}, {dw.max.x, dw.max.y}};
            compression = exr_compression_t(h.compression());
            sized = true;
        } catch (const std::exception&) {  // OpenEXR's C++ API says what is wrong
        }
    }
    if (ctx) exr_finish(&ctx);
    const std::uint64_t size = file_size_of(path);
    if (known && std::uint64_t(chunks) * 8 > size)
        throw IoError(path, "the deep EXR's header claims " + std::to_string(chunks) +
                                " chunks, more than a file of " + std::to_string(size) + " bytes can list");
    const std::int64_t w = std::int64_t(window.max.x) - window.min.x + 1, h = std::int64_t(window.max.y) - window.min.y + 1;
    if (!sized || w < 1 || h < 1) return;  // OpenEXR refuses an empty window itself
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h), ratio = exr::max_compression_ratio(compression);
    if (pixels / ratio > size / sizeof(std::uint32_t))
        throw IoError(path, "the deep EXR's data window declares " + std::to_string(pixels) +
                                " pixels, whose sample counts (4 bytes each) a file of " + std::to_string(size) +
                                " bytes cannot hold at its compression's best ratio (" + std::to_string(ratio) + " to 1)");
}

// After the counts are read: the samples they declare, at their channels' stored size, must
// fit in the file at the compression's best ratio, before a band's sample array is allocated.
void check_declared_samples(const std::string& path, const Imf::Header& h, const detail::PageVector<std::uint32_t>& counts) {
    std::uint64_t total = 0, bytes_per_sample = 0;
    for (std::uint32_t c : counts) total = checked_add<std::uint64_t>(total, c, "a deep EXR's sample count");
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
        bytes_per_sample += it.channel().type == Imf::HALF ? 2 : 4;
    const std::uint64_t size = file_size_of(path), ratio = exr::max_compression_ratio(int(h.compression()));
    if (bytes_per_sample && total / ratio > size / bytes_per_sample)
        throw IoError(path, "the deep EXR's sample counts declare " + std::to_string(total) + " samples of " +
                                std::to_string(bytes_per_sample) + " bytes, more than a file of " + std::to_string(size) +
                                " bytes can hold at its compression's best ratio (" + std::to_string(ratio) + " to 1)");
}

Imf::Slice count_slice(std::uint32_t* first, const Box& rows) {
    return Imf::Slice(Imf::UINT, origin(first, rows, sizeof(std::uint32_t)), sizeof(std::uint32_t),
                      sizeof(std::uint32_t) * std::size_t(rows.width()));
}

}  // namespace

struct DeepReader::State {
    std::string path;
    std::unique_ptr<Imf::MultiPartInputFile> file;
    std::unique_ptr<Imf::DeepScanLineInputPart> scanline;  // one of these two
    std::unique_ptr<Imf::DeepTiledInputPart> tiled;
    std::unique_ptr<detail::CoreDeepReader> core;  // a scanline part it can read, in place of `scanline`
    std::array<std::string, 6> names;
    Box data, display;
    detail::PageVector<std::uint32_t> counts;  // every pixel's, read at open (huge pages: 8 MB for 1080p)
    int tile_h = 1;  // rows of a tile, or of a chunk for `core`

    void set(const Imf::DeepFrameBuffer& fb) {
        if (scanline) scanline->setFrameBuffer(fb);
        else tiled->setFrameBuffer(fb);
    }
    int tile_row(int y) const { return (y - data.y0) / tile_h; }
    // Rows [y0, y1): whole rows for scanlines, whole rows of tiles (the caller's box covers them).
    void read_counts(int y0, int y1) {
        if (scanline) scanline->readPixelSampleCounts(y0, y1 - 1);
        else tiled->readPixelSampleCounts(0, tiled->numXTiles(0) - 1, tile_row(y0), tile_row(y1 - 1), 0);
    }
    void read_pixels(int y0, int y1) {
        if (scanline) scanline->readPixels(y0, y1 - 1);
        else tiled->readTiles(0, tiled->numXTiles(0) - 1, tile_row(y0), tile_row(y1 - 1), 0);
    }
    // Rows that can be read as they are: any for the C++ API's scanlines, whole chunks for
    // `core`, whole tile rows for tiles.
    Box readable(int y0, int y1) const {
        if (scanline && !core) return Box{data.x0, y0, data.x1, y1};
        const int t0 = data.y0 + tile_row(y0) * tile_h, t1 = std::min(data.y1, data.y0 + (tile_row(y1 - 1) + 1) * tile_h);
        return Box{data.x0, t0, data.x1, t1};
    }
    std::vector<std::uint32_t> band_counts;  // the last band's
    std::int64_t nonfinite = 0;               // NaN/Inf among the R, G, B, A read so far
    std::vector<std::string> file_channels;
    std::string data_type;  // the widest of R, G, B, A: "half" or "float" (empty: none of them)
    void read(const Box& rows, DeepImage& d);
    void read_through_cpp_api(DeepImage& d, const std::vector<std::uint32_t>& band_counts);
};

// The samples of `rows` (whole chunks or tiles) straight into a DeepImage's flat array.
void DeepReader::State::read(const Box& rows, DeepImage& d) {
    band_counts.assign(counts.begin() + std::ptrdiff_t(std::size_t(rows.y0 - data.y0) * data.width()),
                       counts.begin() + std::ptrdiff_t(std::size_t(rows.y1 - data.y0) * data.width()));
    d.reset(display, rows, band_counts);  // the band's total is held to the budget here
    if (core) core->read_samples(d);
    else read_through_cpp_api(d, band_counts);
    if (names[3].empty() || names[5].empty())
        for (DeepSample& s : d.all_samples()) {
            if (names[3].empty()) s.a = 1;
            if (names[5].empty()) s.zback = s.z;
        }
    nonfinite += count_nonfinite(d);
}

// The samples of d's rows through OpenEXR's deep frame buffer (tiled and RLE parts), by
// per-pixel pointers for just these rows.
void DeepReader::State::read_through_cpp_api(DeepImage& d, const std::vector<std::uint32_t>& band_counts) {
    const Box rows = d.data();
    BandPointers ptrs;
    ptrs.point(d, rows);
    Imf::DeepFrameBuffer fb;
    for (int c = 0; c < 6; ++c) {
        if (names[c].empty()) continue;
        fb.insert(names[c], Imf::DeepSlice(Imf::FLOAT, origin(ptrs.fields[c].data(), rows, sizeof(char*)), sizeof(char*),
                                           sizeof(char*) * std::size_t(rows.width()), sizeof(DeepSample)));
    }
    std::vector<std::uint32_t> again(band_counts.size());
    fb.insertSampleCountSlice(count_slice(again.data(), rows));
    set(fb);
    // OpenEXR wants the counts of the frame buffer it reads into; they must be the ones
    // the sample array was sized by.
    read_counts(rows.y0, rows.y1);
    if (again != band_counts) throw IoError(path, "the deep EXR's sample counts changed while it was read");
    read_pixels(rows.y0, rows.y1);
}

// Wraps what OpenEXR throws as an IoError naming the file.
template <class F>
auto naming(const std::string& path, F f) -> decltype(f()) {
    try {
        return f();
    } catch (const IoError&) {
        throw;
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot read deep EXR: ") + e.what());
    }
}

DeepReader::DeepReader(const std::string& path) : s_(std::make_unique<State>()) {
    State& s = *s_;
    s.path = path;
    require_regular_file(path, "image");
    if (!exr::is_exr(path)) throw IoError(path, "not an OpenEXR file (deep images are read from deep EXRs)");
    exr::check_header_sizes(path);
    check_declared_pixels(path);
    naming(path, [&] {
        s.file = std::make_unique<Imf::MultiPartInputFile>(path.c_str(), Imf::globalThreadCount());
        const Imf::Header& h = s.file->header(0);
        const std::string type = h.type();
        if (type == Imf::DEEPSCANLINE) s.scanline = std::make_unique<Imf::DeepScanLineInputPart>(*s.file, 0);
        else if (type == Imf::DEEPTILE) s.tiled = std::make_unique<Imf::DeepTiledInputPart>(*s.file, 0);  // level 0
        else throw IoError(path, "not a deep EXR (its first part is " + (type.empty() ? std::string("flat") : type) + ")");
        if (s.tiled) s.tile_h = int(std::min(s.tiled->tileYSize(), 1u << 20));
        s.data = box_of(h.dataWindow());
        s.display = box_of(h.displayWindow());
        if (s.data.empty()) throw IoError(path, "the deep EXR's data window is empty");
        s.names = channel_names(h.channels());
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
            s.file_channels.push_back(it.name());
            for (int f = 0; f < 4; ++f)
                if (s.names[f] == it.name() && (s.data_type.empty() || it.channel().type != Imf::HALF))
                    s.data_type = it.channel().type == Imf::HALF ? "half" : "float";
        }
        if (s.names[4].empty()) throw IoError(path, "the deep EXR has no Z channel (every deep sample needs a depth)");
        const std::size_t pixels = std::size_t(s.data.area());
        reserve_memory(checked_mul<std::size_t>(pixels, sizeof(std::uint32_t), "a deep EXR's sample counts"),
                       "the sample counts of a deep EXR of " + std::to_string(pixels) + " pixels");
        if (s.scanline) s.core = detail::CoreDeepReader::open(path, s.data, s.names);
        if (s.core) {
            s.tile_h = s.core->lines_per_chunk();
            s.core->read_counts(s.counts);
        } else {
            s.counts.resize(pixels);
            Imf::DeepFrameBuffer fb;
            fb.insertSampleCountSlice(count_slice(s.counts.data(), s.data));
            s.set(fb);
            s.read_counts(s.data.y0, s.data.y1);
        }
        check_declared_samples(path, h, s.counts);
        return 0;
    });
}

DeepReader::~DeepReader() = default;
std::int64_t DeepReader::nonfinite() const { return s_->nonfinite; }
std::vector<std::string> DeepReader::channels() const { return s_->file_channels; }
const std::string& DeepReader::data_type() const { return s_->data_type; }
const Box& DeepReader::data() const { return s_->data; }
const Box& DeepReader::display() const { return s_->display; }
const std::string& DeepReader::path() const { return s_->path; }

DeepImage DeepReader::read_rows(int y0, int y1) {
    DeepImage band;
    read_rows(y0, y1, band);
    return band;
}

void DeepReader::read_rows(int y0, int y1, DeepImage& into) {
    State& s = *s_;
    y0 = std::max(y0, s.data.y0);
    y1 = std::min(y1, s.data.y1);
    if (y1 <= y0) return into.reset(s.display, Box{s.data.x0, y0, s.data.x1, y0}, {});
    naming(s.path, [&] {
        const Box want{s.data.x0, y0, s.data.x1, y1}, got = s.readable(y0, y1);
        s.read(got, into);
        if (got == want) return 0;
        // Whole chunks or tiles: the rows asked for, out of the rows read.
        const DeepImage& band = into;
        const std::size_t first = band.index(want.x0, want.y0), n = std::size_t(want.area());
        std::vector<std::uint64_t> offsets(n + 1);
        for (std::size_t i = 0; i <= n; ++i) offsets[i] = band.offset(first + i) - band.offset(first);
        std::vector<DeepSample> samples(band.all_samples().begin() + std::ptrdiff_t(band.offset(first)),
                                        band.all_samples().begin() + std::ptrdiff_t(band.offset(first + n)));
        into = DeepImage(s.display, want, std::move(offsets), std::move(samples));
        return 0;
    });
}

bool is_deep_exr(const std::string& path) {
    if (!exr::is_exr(path)) return false;
    exr::check_header_sizes(path);  // a header comp refuses is an IoError, flat or deep
    try {
        Imf::MultiPartInputFile file(path.c_str(), Imf::globalThreadCount());
        return Imf::isDeepData(file.header(0).type());
    } catch (const std::exception&) {
        return false;
    }
}

DeepImage read_deep(const std::string& path) {
    ReadReport report;
    return read_deep(path, report);
}

DeepImage read_deep(const std::string& path, ReadReport& report) {
    DeepReader reader(path);
    DeepImage d = reader.read_rows(reader.data().y0, reader.data().y1);
    report = reader.report();
    return d;
}

ReadReport DeepReader::report() const {
    ReadReport report;
    report.nonfinite = nonfinite();
    // A deep image's pixels have coverage whatever its samples hold (no samples: alpha 0),
    // so its flattened form needs alpha as an image read with alpha does.
    report.had_alpha = true;
    report.channels = channels();
    report.data_type = data_type();
    return report;
}

namespace {

Imf::Compression deep_compression(const std::string& name) {
    if (name.empty() || name == "zips") return Imf::ZIPS_COMPRESSION;
    if (name == "none") return Imf::NO_COMPRESSION;
    if (name == "rle") return Imf::RLE_COMPRESSION;
    // OpenEXR 3.1 (Debian 12's) refuses ZIP's 16-line blocks for deep data.
    throw Error("EXR compression '" + name + "' cannot store deep data (OpenEXR's deep files take none, rle or zips)");
}

bool half_type(const std::string& t) {
    if (t.empty() || t == "half") return true;
    if (t == "float") return false;
    throw Error("deep EXR data type '" + t + "': deep files store half or float");
}

// One band of rows written: counts, and pointers into the samples (or into `halves`, the
// band's colour converted, when the file stores half).
void write_band(Imf::DeepScanLineOutputFile& out, const DeepImage& d, const Box& rows, bool half,
                std::vector<std::uint32_t>& counts, std::vector<Imath::half>& halves) {
    const std::size_t first = d.index(rows.x0, rows.y0), n = std::size_t(rows.area());
    counts.resize(n);
    for (std::size_t i = 0; i < n; ++i) counts[i] = d.count(first + i);
    const std::uint64_t s0 = d.offset(first), s1 = d.offset(first + n);
    const DeepSample* base = d.all_samples().data();
    if (half) {
        halves.resize(std::size_t(s1 - s0) * 4);
        for (std::uint64_t s = s0; s < s1; ++s)
            for (int c = 0; c < 4; ++c) halves[std::size_t(s - s0) * 4 + c] = Imath::half((&base[s].r)[c]);
    }
    std::vector<const char*> fields[6];
    for (int c = 0; c < 6; ++c) {
        fields[c].resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint64_t s = d.offset(first + i);
            fields[c][i] = half && c < 4 ? reinterpret_cast<const char*>(&halves[std::size_t(s - s0) * 4 + c])
                                         : reinterpret_cast<const char*>(&(&base[s].r)[c]);
        }
    }
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, origin(counts.data(), rows, sizeof(std::uint32_t)),
                                         sizeof(std::uint32_t), sizeof(std::uint32_t) * std::size_t(rows.width())));
    for (int c = 0; c < 6; ++c) {
        const bool h = half && c < 4;
        fb.insert(sample_channels[c],
                  Imf::DeepSlice(h ? Imf::HALF : Imf::FLOAT, origin(fields[c].data(), rows, sizeof(char*)),
                                 sizeof(char*), sizeof(char*) * std::size_t(rows.width()),
                                 h ? 4 * sizeof(Imath::half) : sizeof(DeepSample)));
    }
    out.setFrameBuffer(fb);
    out.writePixels(rows.height());
}

}  // namespace

struct DeepWriter::State {
    std::string path;
    Box data;
    bool half = true;
    bool blank = false;  // the caller's data window is empty: one pixel without samples stands in
    int next_y = 0;      // the first row not written yet
    detail::AtomicFile file;
    exr::AtomicStream stream{file};
    std::unique_ptr<Imf::DeepScanLineOutputFile> out;
    std::vector<std::uint32_t> counts;
    std::vector<Imath::half> halves;

    explicit State(const std::string& p) : path(p), file(p) {}
    template <class F>
    void naming(F f) {
        try {
            f();
        } catch (const IoError&) {
            throw;
        } catch (const std::exception& e) {
            throw IoError(path, std::string("cannot write deep EXR: ") + e.what());
        }
    }
};

DeepWriter::DeepWriter(const std::string& path, const Box& display, const Box& data, const std::string& data_type,
                       const std::string& compression) {
    const Imf::Compression comp = deep_compression(compression);
    const bool half = half_type(data_type);
    s_ = std::make_unique<State>(path);
    State& s = *s_;
    s.half = half;
    // OpenEXR cannot store an empty data window: one pixel without samples is the same picture.
    s.blank = data.empty();
    const Box frame = display.empty() ? (data.empty() ? Box{0, 0, 1, 1} : data) : display;
    s.data = s.blank ? Box{frame.x0, frame.y0, frame.x0 + 1, frame.y0 + 1} : data;
    s.next_y = s.data.y0;
    Imf::Header header(Imath::Box2i({frame.x0, frame.y0}, {frame.x1 - 1, frame.y1 - 1}),
                       Imath::Box2i({s.data.x0, s.data.y0}, {s.data.x1 - 1, s.data.y1 - 1}));
    header.compression() = comp;
    header.setType(Imf::DEEPSCANLINE);
    for (int c = 0; c < 6; ++c)
        header.channels().insert(sample_channels[c], Imf::Channel(half && c < 4 ? Imf::HALF : Imf::FLOAT));
    s.naming([&] { s.out = std::make_unique<Imf::DeepScanLineOutputFile>(s.stream, header, Imf::globalThreadCount()); });
}

DeepWriter::~DeepWriter() = default;  // without commit(): the temporary is removed

void DeepWriter::write(const DeepImage& band) {
    State& s = *s_;
    const Box rows = band.data();
    if (s.blank && band.pixel_count() == 0) return;
    if (rows.x0 != s.data.x0 || rows.x1 != s.data.x1 || rows.y0 != s.next_y || rows.y1 > s.data.y1)
        throw Error("DeepWriter: band " + to_string(rows) + " is not the next rows of " + to_string(s.data) + " (from row " +
                    std::to_string(s.next_y) + ")");
    s.naming([&] {
        for (int y0 = rows.y0; y0 < rows.y1; y0 += rows_per_band)
            write_band(*s.out, band, Box{rows.x0, y0, rows.x1, std::min(rows.y1, y0 + rows_per_band)}, s.half, s.counts,
                       s.halves);
    });
    s.next_y = rows.y1;
}

void DeepWriter::commit() {
    State& s = *s_;
    if (s.blank && s.next_y == s.data.y0) {
        const DeepImage none(s.data, s.data, std::vector<std::uint32_t>(1, 0));
        s.blank = false;
        write(none);
    }
    if (s.next_y != s.data.y1)
        throw Error("DeepWriter: rows " + std::to_string(s.next_y) + " to " + std::to_string(s.data.y1) +
                    " of " + s.path + " were never written");
    s.naming([&] { s.out.reset(); });  // writes the offset table
    s.file.commit();
}

void write_deep(const DeepImage& d, const std::string& path, const std::string& data_type,
                const std::string& compression) {
    DeepWriter out(path, d.display(), d.data(), data_type, compression);
    out.write(d);
    out.commit();
}

}  // namespace comp

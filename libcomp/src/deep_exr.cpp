// comp — deep OpenEXR files (comp/deep.h: read_deep, write_deep) with OpenEXR's own deep
// API. Sample counts are read first and the total held to the memory budget; then the
// samples are read band by band straight into the DeepImage's one flat array, so the only
// per-pixel pointers that exist are those of one band of rows.
#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfDeepFrameBuffer.h>
#include <ImfDeepScanLineInputPart.h>
#include <ImfDeepScanLineOutputFile.h>
#include <ImfDeepTiledInputPart.h>
#include <ImfHeader.h>
#include <ImfMultiPartInputFile.h>
#include <ImfPartType.h>
#include <ImfThreading.h>
#include <Imath/half.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <optional>

#include "atomic_file.h"
#include "comp/deep.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "exr_io.h"
#include "exr_stream.h"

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

// How a scanline or a tiled part reads a band of rows (whole rows of tiles for a tiled
// part): counts first, then samples, each into the frame buffer set last.
struct ScanlineRows {
    Imf::DeepScanLineInputPart& part;
    int band_rows() const { return rows_per_band; }
    void counts(int y0, int y1) { part.readPixelSampleCounts(y0, y1 - 1); }
    void pixels(int y0, int y1) { part.readPixels(y0, y1 - 1); }
    void set(const Imf::DeepFrameBuffer& fb) { part.setFrameBuffer(fb); }
};

struct TiledRows {
    Imf::DeepTiledInputPart& part;
    Box data;
    int band_rows() const { return int(std::min(part.tileYSize(), 1u << 20)); }  // one row of tiles
    int tile_row(int y) const { return (y - data.y0) / band_rows(); }
    void counts(int y0, int y1) { part.readPixelSampleCounts(0, part.numXTiles(0) - 1, tile_row(y0), tile_row(y1 - 1), 0); }
    void pixels(int y0, int y1) { part.readTiles(0, part.numXTiles(0) - 1, tile_row(y0), tile_row(y1 - 1), 0); }
    void set(const Imf::DeepFrameBuffer& fb) { part.setFrameBuffer(fb); }
};

Imf::Slice count_slice(std::uint32_t* first, const Box& rows) {
    return Imf::Slice(Imf::UINT, origin(first, rows, sizeof(std::uint32_t)), sizeof(std::uint32_t),
                      sizeof(std::uint32_t) * std::size_t(rows.width()));
}

template <class Rows>
DeepImage read_part(const Imf::Header& h, Rows rows_of, const std::string& path) {
    const Box data = box_of(h.dataWindow()), display = box_of(h.displayWindow());
    if (data.empty()) throw IoError(path, "the deep EXR's data window is empty");
    const auto names = channel_names(h.channels());
    if (names[4].empty()) throw IoError(path, "the deep EXR has no Z channel (every deep sample needs a depth)");
    const std::size_t pixels = std::size_t(data.area());
    reserve_memory(checked_mul<std::size_t>(pixels, sizeof(std::uint32_t), "a deep EXR's sample counts"),
                   "the sample counts of a deep EXR of " + std::to_string(pixels) + " pixels");
    std::vector<std::uint32_t> counts(pixels);
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(count_slice(counts.data(), data));
    rows_of.set(fb);
    rows_of.counts(data.y0, data.y1);
    DeepImage d(display, data, counts);  // the total is held to the budget here
    BandPointers ptrs;
    std::vector<std::uint32_t> band_counts;
    const int step = std::max(1, rows_of.band_rows());
    for (int y0 = data.y0; y0 < data.y1; y0 += step) {
        const Box rows{data.x0, y0, data.x1, std::min(data.y1, y0 + step)};
        ptrs.point(d, rows);
        Imf::DeepFrameBuffer band;
        for (int c = 0; c < 6; ++c) {
            if (names[c].empty()) continue;
            band.insert(names[c], Imf::DeepSlice(Imf::FLOAT, origin(ptrs.fields[c].data(), rows, sizeof(char*)),
                                                 sizeof(char*), sizeof(char*) * std::size_t(rows.width()),
                                                 sizeof(DeepSample)));
        }
        band_counts.resize(std::size_t(rows.area()));
        band.insertSampleCountSlice(count_slice(band_counts.data(), rows));
        rows_of.set(band);
        // OpenEXR wants the counts of the frame buffer it reads into; they must be the ones
        // the sample array was sized by.
        rows_of.counts(rows.y0, rows.y1);
        if (!std::equal(band_counts.begin(), band_counts.end(), counts.begin() + std::ptrdiff_t(d.index(rows.x0, rows.y0))))
            throw IoError(path, "the deep EXR's sample counts changed while it was read");
        rows_of.pixels(rows.y0, rows.y1);
    }
    for (DeepSample& s : d.all_samples()) {
        if (names[3].empty()) s.a = 1;
        if (names[5].empty()) s.zback = s.z;
    }
    return d;
}

}  // namespace

bool is_deep_exr(const std::string& path) {
    if (!exr::is_exr(path)) return false;
    try {
        exr::check_header_sizes(path);
        Imf::MultiPartInputFile file(path.c_str(), Imf::globalThreadCount());
        return Imf::isDeepData(file.header(0).type());
    } catch (const std::exception&) {
        return false;
    }
}

DeepImage read_deep(const std::string& path) {
    require_regular_file(path, "image");
    if (!exr::is_exr(path)) throw IoError(path, "not an OpenEXR file (deep images are read from deep EXRs)");
    exr::check_header_sizes(path);
    try {
        Imf::MultiPartInputFile file(path.c_str(), Imf::globalThreadCount());
        const std::string type = file.header(0).type();
        if (type == Imf::DEEPSCANLINE) {
            Imf::DeepScanLineInputPart part(file, 0);
            return read_part(part.header(), ScanlineRows{part}, path);
        }
        if (type == Imf::DEEPTILE) {  // level 0 of a mipmapped file
            Imf::DeepTiledInputPart part(file, 0);
            return read_part(part.header(), TiledRows{part, box_of(part.header().dataWindow())}, path);
        }
        throw IoError(path, "not a deep EXR (its first part is " + (type.empty() ? std::string("flat") : type) + ")");
    } catch (const IoError&) {
        throw;
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot read deep EXR: ") + e.what());
    }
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

void write_deep(const DeepImage& d, const std::string& path, const std::string& data_type,
                const std::string& compression) {
    const Imf::Compression comp = deep_compression(compression);
    const bool half = half_type(data_type);
    // OpenEXR cannot store an empty data window: one pixel without samples is the same picture.
    std::optional<DeepImage> blank;
    if (d.pixel_count() == 0) {
        const Box frame = d.display().empty() ? Box{0, 0, 1, 1} : d.display();
        blank.emplace(frame, Box{frame.x0, frame.y0, frame.x0 + 1, frame.y0 + 1}, std::vector<std::uint32_t>(1, 0));
    }
    const DeepImage& src = blank ? *blank : d;
    const Box data = src.data(), display = src.display().empty() ? data : src.display();
    Imf::Header header(Imath::Box2i({display.x0, display.y0}, {display.x1 - 1, display.y1 - 1}),
                       Imath::Box2i({data.x0, data.y0}, {data.x1 - 1, data.y1 - 1}));
    header.compression() = comp;
    header.setType(Imf::DEEPSCANLINE);
    for (int c = 0; c < 6; ++c)
        header.channels().insert(sample_channels[c], Imf::Channel(half && c < 4 ? Imf::HALF : Imf::FLOAT));
    detail::AtomicFile file(path);
    try {
        exr::AtomicStream stream(file);
        {
            Imf::DeepScanLineOutputFile out(stream, header, Imf::globalThreadCount());
            std::vector<std::uint32_t> counts;
            std::vector<Imath::half> halves;
            for (int y0 = data.y0; y0 < data.y1; y0 += rows_per_band)
                write_band(out, src, Box{data.x0, y0, data.x1, std::min(data.y1, y0 + rows_per_band)}, half, counts, halves);
        }
        file.commit();
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot write deep EXR: ") + e.what());
    }
}

}  // namespace comp

// ZIP and ZIPS EXR output (libcomp/src/exr_write_zip.cpp: OpenEXRCore's encode pipeline
// with ISA-L's deflate by default, libdeflate's at a level asked for), checked by OpenEXR's
// own reader (zlib's inflate) and by comp's: every channel bit for bit (half and float
// colour, Z, an input's other channels in their own types), the header's attributes and
// windows, at sizes around a ZIP chunk's 16 rows, written whole and band by band; noise that
// deflate cannot shrink is stored raw, chunk by chunk.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <Imath/half.h>
#include <gtest/gtest.h>
#include <openexr.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "comp/io.h"
#include "comp/stream.h"
#include "support/files.h"

namespace {

using comp::Box;
using comp::Image;

// Every channel of an EXR as raw bits (a half in the low 16 of 32), by name.
using Planes = std::map<std::string, std::vector<std::uint32_t>>;

Planes read_planes(const std::string& path, Imf::Header* header = nullptr) {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    const std::size_t w = std::size_t(dw.max.x - dw.min.x + 1), h = std::size_t(dw.max.y - dw.min.y + 1);
    Planes planes;
    Imf::FrameBuffer fb;
    for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
        auto& p = planes[it.name()];
        p.assign(w * h, 0);
        char* base = reinterpret_cast<char*>(p.data()) - (std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(w)) * 4;
        fb.insert(it.name(), Imf::Slice(it.channel().type, base, 4, 4 * w));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    if (header) *header = in.header();
    return planes;
}

// An input as a renderer writes it, uncompressed: RGBA in `colour`, Z, an AOV in half and
// an id in uint, with attributes. R is noise (deflate gains little on it), G a ramp, B flat.
void write_input(const std::string& path, const Box& display, const Box& data, Imf::PixelType colour) {
    Imf::Header h(Imath::Box2i({display.x0, display.y0}, {display.x1 - 1, display.y1 - 1}),
                  Imath::Box2i({data.x0, data.y0}, {data.x1 - 1, data.y1 - 1}), 1.f, Imath::V2f(0, 0), 1.f,
                  Imf::INCREASING_Y, Imf::NO_COMPRESSION);
    const std::vector<std::pair<std::string, Imf::PixelType>> channels = {
        {"R", colour}, {"G", colour}, {"B", colour}, {"A", colour}, {"Z", Imf::FLOAT}, {"diffuse.R", Imf::HALF}, {"id", Imf::UINT}};
    for (const auto& [n, t] : channels) h.channels().insert(n, Imf::Channel(t));
    Imf::addOwner(h, "zip dept");
    Imf::addWorldToCamera(h, Imath::M44f(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 4, 5, 6, 1));
    h.insert("studio:note", Imf::StringAttribute("kept as written"));
    const std::size_t w = std::size_t(data.width()), n = w * std::size_t(data.height());
    Planes planes;
    std::uint32_t seed = 99;
    for (std::size_t i = 0; i < n; ++i) {
        seed = seed * 1664525u + 1013904223u;
        const float r = float(seed >> 9) / 8388608.f, g = float(i % w) / float(w), b = 0.5f, a = 1.f;
        const float values[4] = {r, g, b, a};
        for (int c = 0; c < 4; ++c) {
            std::uint32_t bits;
            if (colour == Imf::HALF) bits = Imath::half(values[c]).bits();
            else std::memcpy(&bits, &values[c], 4);
            planes[channels[std::size_t(c)].first].push_back(bits);
        }
        const float z = 1.f + float(i) * 0.25f;
        std::uint32_t zbits;
        std::memcpy(&zbits, &z, 4);
        planes["Z"].push_back(zbits);
        planes["diffuse.R"].push_back(Imath::half(float(i % 97) * 0.125f).bits());
        planes["id"].push_back(std::uint32_t(i * 2654435761u));
    }
    Imf::FrameBuffer fb;
    for (const auto& [name, t] : channels) {
        char* base = reinterpret_cast<char*>(planes[name].data()) -
                     (std::ptrdiff_t(data.x0) + std::ptrdiff_t(data.y0) * std::ptrdiff_t(w)) * 4;
        fb.insert(name, Imf::Slice(t, base, 4, 4 * w));
    }
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(data.height());
}

struct Shape {
    Box display, data;
};

class ExrZipWrite : public ::testing::TestWithParam<const char*> {
  protected:
    comp::test::TempDir dir{"comp_exr_zip_write"};
    std::string file(const std::string& name) const { return dir.file(name); }

    // Writes `in`'s picture, Z, other channels and metadata as `type` with the test's
    // compression, whole or in bands of `band_rows`, and checks the file.
    void check(const std::string& in, const std::string& out, const char* type, int band_rows) {
        comp::ReadReport report;
        const Image img = comp::read(in, {}, report);
        comp::WriteOptions wo;
        wo.data_type = type;
        wo.compression = GetParam();
        wo.metadata = report.metadata;
        wo.other_channels = report.other_channels;
        if (band_rows == 0) {
            comp::write(img, out, wo);
        } else {
            auto sink = comp::open_exr_band_sink(out, img.display(), img.data(), wo);
            ASSERT_TRUE(sink);
            const Box& d = img.data();
            for (int y0 = d.y0; y0 < d.y1; y0 += band_rows) {
                const int y1 = std::min(d.y1, y0 + band_rows);
                Image band(img.display(), Box{d.x0, y0, d.x1, y1}, comp::Init::Zero, true);
                for (int y = y0; y < y1; ++y) {
                    std::memcpy(band.row(y), img.row(y), std::size_t(d.width()) * 16);
                    std::memcpy(band.depth_row(y), img.depth_row(y), std::size_t(d.width()) * 4);
                }
                sink->write(band);
            }
            sink->commit();
        }
        Imf::Header in_header, out_header;
        const Planes want = read_planes(in, &in_header), got = read_planes(out, &out_header);
        EXPECT_EQ(got, want);  // every channel, bit for bit, by OpenEXR's zlib inflate
        EXPECT_EQ(out_header.compression(), std::string(GetParam()).rfind("zips", 0) == 0 ? Imf::ZIPS_COMPRESSION : Imf::ZIP_COMPRESSION);
        EXPECT_EQ(out_header.dataWindow(), in_header.dataWindow());
        EXPECT_EQ(out_header.displayWindow(), in_header.displayWindow());
        ASSERT_TRUE(Imf::hasOwner(out_header));
        EXPECT_EQ(Imf::owner(out_header), "zip dept");
        EXPECT_EQ(Imf::worldToCamera(out_header), Imf::worldToCamera(in_header));
        ASSERT_NE(out_header.findTypedAttribute<Imf::StringAttribute>("studio:note"), nullptr);
        EXPECT_EQ(out_header.typedAttribute<Imf::StringAttribute>("studio:note").value(), "kept as written");
        // comp's own reader (libdeflate's inflate) gives back the image written.
        const Image back = comp::read(out);
        ASSERT_EQ(back.data(), img.data());
        ASSERT_TRUE(back.has_depth());
        for (int y = img.data().y0; y < img.data().y1; ++y) {
            EXPECT_EQ(std::memcmp(back.row(y), img.row(y), std::size_t(img.data().width()) * 16), 0) << "row " << y;
            EXPECT_EQ(std::memcmp(back.depth_row(y), img.depth_row(y), std::size_t(img.data().width()) * 4), 0) << "row " << y;
        }
    }
};

// One row, a chunk and a row (17), one column, three chunks with a partial last one, data
// windows away from the origin and inside or beyond the frame.
const std::vector<Shape> shapes = {
    {{0, 0, 37, 1}, {0, 0, 37, 1}},
    {{0, 0, 8, 20}, {-3, 7, 2, 24}},
    {{0, 0, 4, 4}, {2, -5, 3, 35}},
    {{0, 0, 64, 33}, {0, 0, 64, 33}},
};

TEST_P(ExrZipWrite, HalfAndFloatRoundTripBitExactWithZAovsAndMetadata) {
    for (std::size_t s = 0; s < shapes.size(); ++s)
        for (const char* type : {"half", "float"}) {
            SCOPED_TRACE(std::string(type) + ", data window " + comp::to_string(shapes[s].data));
            const std::string in = file("in" + std::to_string(s) + type + ".exr");
            write_input(in, shapes[s].display, shapes[s].data, std::string(type) == "half" ? Imf::HALF : Imf::FLOAT);
            check(in, file("whole.exr"), type, 0);
            // Bands of 5 rows: chunks of 16 rows are completed across three or four calls.
            check(in, file("banded.exr"), type, 5);
            check(in, file("banded_big.exr"), type, 40);
        }
}

// "zip" and "zips": ISA-L; with a level: libdeflate.
INSTANTIATE_TEST_SUITE_P(Compressions, ExrZipWrite, ::testing::Values("zip", "zips", "zip:1", "zip:9", "zips:4"));

// Every chunk's (packed, unpacked) sizes, as OpenEXRCore reads them.
std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_sizes(const std::string& path) {
    exr_context_t ctx = nullptr;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> sizes;
    if (exr_start_read(&ctx, path.c_str(), &init) != EXR_ERR_SUCCESS) return sizes;
    int32_t chunks = 0, lines = 0;
    exr_attr_box2i_t dw{};
    exr_get_chunk_count(ctx, 0, &chunks);
    exr_get_scanlines_per_chunk(ctx, 0, &lines);
    exr_get_data_window(ctx, 0, &dw);
    for (int32_t c = 0; c < chunks; ++c) {
        exr_chunk_info_t ci;
        if (exr_read_scanline_chunk_info(ctx, 0, dw.min.y + c * lines, &ci) == EXR_ERR_SUCCESS)
            sizes.emplace_back(ci.packed_size, ci.unpacked_size);
    }
    exr_finish(&ctx);
    return sizes;
}

// Random bits in every channel (finite: an exponent's top bit cleared), odd sizes: no chunk
// deflates smaller, so each is stored raw, by both deflaters, and both readers read the
// values back bit for bit.
TEST(ExrZipWriteNoise, IncompressibleChunksAreStoredRawAndReadBackExactly) {
    comp::test::TempDir dir("comp_exr_zip_noise");
    const Box frame{0, 0, 37, 21};
    for (const char* type : {"float", "half"}) {
        const bool half = std::string(type) == "half";
        Image img(frame, frame);
        std::uint32_t seed = 5;
        std::map<std::string, std::vector<std::uint32_t>> want;  // the file's bits, by channel
        const char* names[4] = {"R", "G", "B", "A"};
        for (int y = 0; y < frame.y1; ++y)
            for (int x = 0; x < frame.x1; ++x)
                for (int c = 0; c < 4; ++c) {
                    seed = seed * 1664525u + 1013904223u;
                    float v;
                    std::uint32_t bits = seed & 0xbfffffffu;
                    if (half) {
                        bits = (seed >> 16) & 0xbfffu;
                        Imath::half h;
                        h.setBits(std::uint16_t(bits));
                        v = float(h);
                    } else {
                        std::memcpy(&v, &bits, 4);
                    }
                    img.row(y)[4 * x + c] = v;
                    want[names[c]].push_back(bits);
                }
        for (const char* compression : {"zip", "zips", "zip:6", "zips:6"}) {
            SCOPED_TRACE(std::string(type) + ", " + compression);
            const std::string out = dir.file(std::string(compression) + type + ".exr");
            comp::WriteOptions wo;
            wo.data_type = type;
            wo.compression = compression;
            comp::write(img, out, wo);
            const auto sizes = chunk_sizes(out);
            ASSERT_EQ(sizes.size(), std::string(compression).rfind("zips", 0) == 0 ? 21u : 2u);
            for (const auto& [packed, unpacked] : sizes) EXPECT_EQ(packed, unpacked);
            EXPECT_EQ(read_planes(out), want);  // OpenEXR's reader
            const Image back = comp::read(out);  // comp's
            ASSERT_EQ(back.data(), frame);
            for (int y = 0; y < frame.y1; ++y)
                EXPECT_EQ(std::memcmp(back.row(y), img.row(y), std::size_t(frame.x1) * 16), 0) << "row " << y;
        }
    }
}

// The level changes the size, not the pixels. A level asked for (libdeflate's) gives files no
// larger than OpenEXR's zlib at its default level (4) on the same image; the default (ISA-L's,
// for speed) one a few percent larger (6.2 % on this image, whose R is noise; 2.2 % on the
// 8 x 4K chain's output), and not libdeflate's.
TEST(ExrZipWriteLevel, ALevelIsNoLargerThanOpenExrsZlibAndTheDefaultIsClose) {
    comp::test::TempDir dir("comp_exr_zip_level");
    write_input(dir.file("in.exr"), {0, 0, 256, 64}, {0, 0, 256, 64}, Imf::FLOAT);
    const Planes want = read_planes(dir.file("in.exr"));
    {  // OpenEXR's own writer, zlib at its default level
        Imf::InputFile in(dir.file("in.exr").c_str());
        Imf::Header h = in.header();
        h.compression() = Imf::ZIP_COMPRESSION;
        Imf::OutputFile out(dir.file("zlib.exr").c_str(), h);
        Imf::FrameBuffer fb;
        std::map<std::string, std::vector<std::uint32_t>> planes = want;
        for (auto& [name, p] : planes)
            fb.insert(name, Imf::Slice(h.channels().findChannel(name)->type, reinterpret_cast<char*>(p.data()), 4, 4 * 256));
        out.setFrameBuffer(fb);
        out.writePixels(64);
    }
    comp::ReadReport report;
    const Image img = comp::read(dir.file("in.exr"), {}, report);
    comp::WriteOptions wo;
    wo.data_type = "float";
    wo.other_channels = report.other_channels;
    std::map<std::string, std::uintmax_t> sizes;
    for (const char* c : {"zip", "zip:1", "zip:4", "zip:9"}) {
        wo.compression = c;
        comp::write(img, dir.file(std::string(c) + ".exr"), wo);
        EXPECT_EQ(read_planes(dir.file(std::string(c) + ".exr")), want) << c;
        sizes[c] = std::filesystem::file_size(dir.file(std::string(c) + ".exr"));
    }
    const std::uintmax_t zlib = std::filesystem::file_size(dir.file("zlib.exr"));
    EXPECT_LE(sizes["zip:4"], zlib);
    EXPECT_LT(sizes["zip:9"], sizes["zip:1"]);
    EXPECT_NE(sizes["zip"], sizes["zip:4"]);
    EXPECT_LE(double(sizes["zip"]), 1.1 * double(zlib));
}

}  // namespace

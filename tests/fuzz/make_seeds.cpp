// Writes the seeds that OpenImageIO cannot write, with OpenEXR's own writers. For exr_fuzz
// (tests/fuzz/seeds/exr): a file of AOV layers, a two-part file (the layer and part
// choosers, exr_layers.cpp), and float B44 and half DWAB files (which the fast path hands to
// OpenEXR's C++ reader, exr_fallback.cpp). For deep_fuzz (tests/fuzz/seeds/deep): 6 x 5 pixels of 0 to 3 samples each (R, G, B, A half; Z, ZBack float), deep
// scanline and deep tiled (3 x 2 tiles), in each compression OpenEXR 3.1 stores deep data
// with (none, rle, zips), plus a zips scanline file without A and ZBack. Not built by
// CMake; by hand:
//   g++ -std=c++17 tests/fuzz/make_deep_seeds.cpp $(pkg-config --cflags --libs OpenEXR) -o mds
//   ./mds tests/fuzz/seeds
#include <ImfChannelList.h>
#include <ImfDeepFrameBuffer.h>
#include <ImfDeepScanLineOutputFile.h>
#include <ImfDeepTiledOutputFile.h>
#include <ImfHeader.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfTileDescription.h>
#include <Imath/half.h>

#include <string>
#include <vector>

namespace {

constexpr int w = 6, h = 5;

struct Samples {
    std::vector<unsigned> counts = std::vector<unsigned>(w * h);
    std::vector<std::vector<Imath::half>> colour[4];
    std::vector<std::vector<float>> depth[2];
    std::vector<char*> ptr[6];

    Samples() {
        for (auto& c : colour) c.resize(w * h);
        for (auto& d : depth) d.resize(w * h);
        for (auto& p : ptr) p.resize(w * h);
        for (int i = 0; i < w * h; ++i) {
            counts[i] = unsigned(i * 7 % 4);
            for (int c = 0; c < 4; ++c) colour[c][i].assign(counts[i], Imath::half(c == 3 ? 0.5f : 0.1f * float(c + 1)));
            for (int d = 0; d < 2; ++d) {
                depth[d][i].resize(counts[i]);
                for (unsigned s = 0; s < counts[i]; ++s) depth[d][i][s] = 1.f + float(s) + 0.5f * float(d);
            }
            for (int c = 0; c < 4; ++c) ptr[c][i] = reinterpret_cast<char*>(colour[c][i].data());
            for (int d = 0; d < 2; ++d) ptr[4 + d][i] = reinterpret_cast<char*>(depth[d][i].data());
        }
    }
    Imf::DeepFrameBuffer frame_buffer(bool zback, bool alpha) {
        Imf::DeepFrameBuffer fb;
        fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()), sizeof(unsigned),
                                             sizeof(unsigned) * w));
        const char* names[6] = {"R", "G", "B", "A", "Z", "ZBack"};
        for (int c = 0; c < 6; ++c) {
            if ((c == 5 && !zback) || (c == 3 && !alpha)) continue;
            const bool half = c < 4;
            fb.insert(names[c], Imf::DeepSlice(half ? Imf::HALF : Imf::FLOAT, reinterpret_cast<char*>(ptr[c].data()),
                                               sizeof(char*), sizeof(char*) * w, half ? 2 : 4));
        }
        return fb;
    }
};

Imf::Header header(Imf::Compression compression, bool tiled, bool zback, bool alpha) {
    Imf::Header hd(w, h);
    hd.compression() = compression;
    hd.setType(tiled ? Imf::DEEPTILE : Imf::DEEPSCANLINE);
    if (tiled) hd.setTileDescription(Imf::TileDescription(3, 2, Imf::ONE_LEVEL));
    const char* names[6] = {"R", "G", "B", "A", "Z", "ZBack"};
    for (int c = 0; c < 6; ++c)
        if (!((c == 5 && !zback) || (c == 3 && !alpha))) hd.channels().insert(names[c], Imf::Channel(c < 4 ? Imf::HALF : Imf::FLOAT));
    return hd;
}

// A flat 4 x 3 header of `names`, all of `type`.
Imf::Header flat_header(const std::vector<std::string>& names, Imf::PixelType type, Imf::Compression compression,
                        const std::string& part = "") {
    Imf::Header hd(4, 3);
    hd.compression() = compression;
    for (const std::string& n : names) hd.channels().insert(n, Imf::Channel(type));
    if (!part.empty()) {
        hd.setName(part);
        hd.setType(Imf::SCANLINEIMAGE);
    }
    return hd;
}

// Every channel of `hd` from one plane of 4 x 3 values, in the channel's own type.
struct FlatPixels {
    std::vector<float> plane = std::vector<float>(12);
    std::vector<Imath::half> halves = std::vector<Imath::half>(12);
    Imf::FrameBuffer frame;
    explicit FlatPixels(const Imf::Header& hd) {
        for (int i = 0; i < 12; ++i) halves[i] = plane[i] = 0.05f * float(i);
        for (auto it = hd.channels().begin(); it != hd.channels().end(); ++it) {
            const bool half = it.channel().type == Imf::HALF;
            char* base = half ? reinterpret_cast<char*>(halves.data()) : reinterpret_cast<char*>(plane.data());
            const std::size_t size = half ? sizeof(Imath::half) : sizeof(float);
            frame.insert(it.name(), Imf::Slice(it.channel().type, base, size, 4 * size));
        }
    }
};

void write_flat(const std::string& path, const Imf::Header& hd) {
    Imf::OutputFile out(path.c_str(), hd);
    FlatPixels px(hd);
    out.setFrameBuffer(px.frame);
    out.writePixels(3);
}

void write_flat_seeds(const std::string& dir) {
    const std::vector<std::string> rgba = {"R", "G", "B", "A"};
    write_flat(dir + "/aov-layers.exr",
               flat_header({"R", "G", "B", "A", "diffuse.R", "diffuse.G", "diffuse.B", "spec.R", "spec.G", "spec.B", "spec.A"},
                           Imf::HALF, Imf::ZIP_COMPRESSION));
    write_flat(dir + "/rgba-float-b44.exr", flat_header(rgba, Imf::FLOAT, Imf::B44_COMPRESSION));
    write_flat(dir + "/rgba-half-dwab.exr", flat_header(rgba, Imf::HALF, Imf::DWAB_COMPRESSION));
    const Imf::Header parts[2] = {flat_header(rgba, Imf::HALF, Imf::ZIPS_COMPRESSION, "left"),
                                  flat_header({"R", "G", "B", "A", "Z"}, Imf::HALF, Imf::RLE_COMPRESSION, "right")};
    Imf::MultiPartOutputFile out((dir + "/two-parts.exr").c_str(), parts, 2);
    for (int i = 0; i < 2; ++i) {
        Imf::OutputPart part(out, i);
        FlatPixels px(parts[i]);
        part.setFrameBuffer(px.frame);
        part.writePixels(3);
    }
}

}  // namespace

int main(int argc, char** argv) {
    const std::string seeds = argc > 1 ? argv[1] : ".", dir = seeds + "/deep";
    write_flat_seeds(seeds + "/exr");
    Samples s;
    const std::pair<Imf::Compression, const char*> comps[] = {
        {Imf::NO_COMPRESSION, "none"}, {Imf::RLE_COMPRESSION, "rle"}, {Imf::ZIPS_COMPRESSION, "zips"}};
    for (const auto& [c, name] : comps) {
        {
            Imf::DeepScanLineOutputFile out((dir + "/scanline-" + name + ".exr").c_str(), header(c, false, true, true));
            out.setFrameBuffer(s.frame_buffer(true, true));
            out.writePixels(h);
        }
        Imf::DeepTiledOutputFile out((dir + "/tiled-" + name + ".exr").c_str(), header(c, true, true, true));
        out.setFrameBuffer(s.frame_buffer(true, true));
        out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
    }
    Imf::DeepScanLineOutputFile out((dir + "/scanline-z-only.exr").c_str(), header(Imf::ZIPS_COMPRESSION, false, false, false));
    out.setFrameBuffer(s.frame_buffer(false, false));
    out.writePixels(h);
}

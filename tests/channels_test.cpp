// Real files: AOV layers and parts chosen by name, every EXR compression read back (DWA
// through OpenEXR's C++ reader where OpenEXRCore has no decoder), the output type following
// the inputs, what an output loses said once (or refused with --strict), and grey or RGB
// inputs written grey or RGB again. Library and command. Files with layers and parts are
// written here with OpenEXR's C++ API (<ImfOutputFile.h>), as a renderer writes them.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "comp/error.h"
#include "comp/io.h"
#include "comp/stream.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace {

using comp::Box;
using comp::Image;
using comp::test::max_abs_error;
using comp::test::same_bits;

// One named channel of a test file: every pixel holds value + x / 100 + y / 1000.
struct Plane {
    std::string name;
    float value;
    Imf::PixelType type = Imf::FLOAT;
};

float plane_value(const Plane& p, int x, int y) { return p.value + float(x) / 100.f + float(y) / 1000.f; }

constexpr int W = 8, H = 6;

Imf::Header header_of(const std::vector<Plane>& planes, const std::string& part_name = "") {
    Imf::Header h(W, H);
    for (const Plane& p : planes) h.channels().insert(p.name, Imf::Channel(p.type));
    if (!part_name.empty()) {
        h.setName(part_name);
        h.setType(Imf::SCANLINEIMAGE);
    }
    return h;
}

// The planes' values, as floats (OpenEXR converts to half where a channel is half).
struct Pixels {
    std::vector<std::vector<float>> values;
    Imf::FrameBuffer frame;
    explicit Pixels(const std::vector<Plane>& planes) : values(planes.size(), std::vector<float>(W * H)) {
        for (std::size_t i = 0; i < planes.size(); ++i) {
            for (int y = 0; y < H; ++y)
                for (int x = 0; x < W; ++x) values[i][y * W + x] = plane_value(planes[i], x, y);
            if (planes[i].type == Imf::UINT)  // uint 0 has the bits of float 0
                std::fill(values[i].begin(), values[i].end(), 0.f);
            frame.insert(planes[i].name, Imf::Slice(planes[i].type == Imf::UINT ? Imf::UINT : Imf::FLOAT,
                                                    reinterpret_cast<char*>(values[i].data()), sizeof(float),
                                                    sizeof(float) * W));
        }
    }
};

void write_layers(const std::string& path, const std::vector<Plane>& planes) {
    Imf::OutputFile out(path.c_str(), header_of(planes));
    Pixels px(planes);
    out.setFrameBuffer(px.frame);
    out.writePixels(H);
}

void write_parts(const std::string& path, const std::vector<std::pair<std::string, std::vector<Plane>>>& parts) {
    std::vector<Imf::Header> headers;
    for (const auto& [name, planes] : parts) headers.push_back(header_of(planes, name));
    Imf::MultiPartOutputFile out(path.c_str(), headers.data(), int(headers.size()));
    for (std::size_t i = 0; i < parts.size(); ++i) {
        Imf::OutputPart part(out, int(i));
        Pixels px(parts[i].second);
        part.setFrameBuffer(px.frame);
        part.writePixels(H);
    }
}

const std::vector<Plane> aov_planes = {
    {"R", 0.1f}, {"G", 0.2f}, {"B", 0.3f}, {"A", 0.9f},
    {"diffuse.R", 0.4f}, {"diffuse.G", 0.5f}, {"diffuse.B", 0.6f},
    {"specular.R", 0.01f}, {"specular.G", 0.02f}, {"specular.B", 0.03f}, {"specular.A", 0.5f},
};

class Channels : public ::testing::Test {
  protected:
    void SetUp() override {
        folder_.emplace("comp_channels_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    }
    void TearDown() override {
        if (HasFailure()) folder_->keep();
    }
    std::string file(const std::string& name) const { return folder_->file(name); }
    comp::test::CommandResult comp(const std::vector<std::string>& args) {
        return comp::test::run_comp(args, folder_->path());
    }

  private:
    std::optional<comp::test::TempDir> folder_;
};

// The pixel at (x, y) has (r, g, b, a) of the planes named, within half's precision.
void expect_planes(const Image& img, const std::vector<Plane>& planes, const std::string& r, const std::string& g,
                   const std::string& b, const std::string& a, float tolerance = 0) {
    std::map<std::string, const Plane*> by_name;
    for (const Plane& p : planes) by_name[p.name] = &p;
    const std::string names[4] = {r, g, b, a};
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 4; ++c) {
                const float want = names[c].empty() ? 1.f : plane_value(*by_name.at(names[c]), x, y);
                ASSERT_NEAR(img.at(x, y)[c], want, tolerance) << "pixel (" << x << ", " << y << ") channel " << c;
            }
}

TEST_F(Channels, LayerChoosesTheAovAndTakesTheMainAlphaWhenItHasNone) {
    write_layers(file("beauty.exr"), aov_planes);
    expect_planes(comp::read(file("beauty.exr")), aov_planes, "R", "G", "B", "A");
    comp::ReadOptions diffuse;
    diffuse.layer = "diffuse";
    expect_planes(comp::read(file("beauty.exr"), diffuse), aov_planes, "diffuse.R", "diffuse.G", "diffuse.B", "A");
    comp::ReadOptions specular;
    specular.layer = "specular";
    expect_planes(comp::read(file("beauty.exr"), specular), aov_planes, "specular.R", "specular.G", "specular.B",
                  "specular.A");
    // Band by band, the same.
    auto source = comp::open_band_source(file("beauty.exr"), diffuse);
    Image band(source->display(), Box{});
    band.reset_data_window(source->data());
    source->read(band);
    EXPECT_TRUE(same_bits(band, comp::read(file("beauty.exr"), diffuse)));
}

TEST_F(Channels, UnknownLayerListsTheLayersTheFileHas) {
    write_layers(file("beauty.exr"), aov_planes);
    comp::ReadOptions o;
    o.layer = "difuse";
    try {
        comp::read(file("beauty.exr"), o);
        FAIL() << "read an unknown layer";
    } catch (const comp::IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("no layer 'difuse'"), std::string::npos) << m;
        EXPECT_NE(m.find("'diffuse', 'specular'"), std::string::npos) << m;
    }
}

TEST_F(Channels, LayerOfAFileTheFastPathDeclinesIsChosenTheSameWay) {
    // uint channels send the file to the general path (libcomp/oiio): the same layer rule applies.
    std::vector<Plane> planes = aov_planes;
    planes[4].type = Imf::UINT;  // diffuse.R as uint: the fast path does not decode uint colour
    write_layers(file("mixed.exr"), planes);
    comp::ReadOptions o;
    o.layer = "specular";
    expect_planes(comp::read(file("mixed.exr"), o), planes, "specular.R", "specular.G", "specular.B", "specular.A");
}

TEST_F(Channels, PartsByNameOrIndexAndAmbiguousStereoIsAnError) {
    const std::vector<Plane> left = {{"R", 0.1f}, {"G", 0.2f}, {"B", 0.3f}};
    const std::vector<Plane> right = {{"R", 0.7f}, {"G", 0.8f}, {"B", 0.9f}};
    write_parts(file("stereo.exr"), {{"left", left}, {"right", right}});
    try {
        comp::read(file("stereo.exr"));
        FAIL() << "read an ambiguous multi-part file";
    } catch (const comp::IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("'left', 'right'"), std::string::npos) << m;
        EXPECT_NE(m.find("say which"), std::string::npos) << m;
    }
    comp::ReadOptions by_name;
    by_name.part = "right";
    expect_planes(comp::read(file("stereo.exr"), by_name), right, "R", "G", "B", "");
    comp::ReadOptions by_index;
    by_index.part = "0";
    expect_planes(comp::read(file("stereo.exr"), by_index), left, "R", "G", "B", "");
    comp::ReadOptions unknown;
    unknown.part = "centre";
    EXPECT_THROW(comp::read(file("stereo.exr"), unknown), comp::IoError);
}

TEST_F(Channels, MultiPartWithOneColourPartTakesItAndSaysSo) {
    const std::vector<Plane> depth = {{"Z", 5.f}};
    const std::vector<Plane> beauty = {{"R", 0.1f}, {"G", 0.2f}, {"B", 0.3f}, {"A", 1.f}};
    write_parts(file("parts.exr"), {{"depth", depth}, {"beauty", beauty}});
    comp::ReadReport report;
    expect_planes(comp::read(file("parts.exr"), {}, report), beauty, "R", "G", "B", "A");
    EXPECT_NE(report.part.find("part 1 ('beauty') of 2"), std::string::npos) << report.part;
}

// Every compression comp writes, read back by comp (whole and band by band), half and float.
TEST_F(Channels, EveryCompressionRoundTripsThroughComp) {
    std::mt19937 rng(10);
    const Image img = comp::test::random_image(rng, Box{0, 0, 67, 45}, Box{0, 0, 67, 45});
    // Lossy: pxr24 keeps 24 bits of a float, b44 compresses half 4x4 blocks, DWA is a DCT.
    // On uniform noise B44's 4x4 blocks of half deltas lose up to about 0.13; float channels
    // it stores as they are.
    const std::map<std::string, float> lossy = {{"pxr24", 1e-4f}, {"b44", 0.15f}, {"b44a", 0.15f},
                                                {"dwaa", 0.05f},  {"dwab", 0.05f}};
    for (const char* type : {"half", "float"})
        for (const char* compression : {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"}) {
            SCOPED_TRACE(std::string(compression) + " " + type);
            comp::WriteOptions wo;
            wo.compression = compression;
            wo.data_type = type;
            const std::string path = file(std::string(compression) + "-" + type + ".exr");
            comp::write(img, path, wo);
            const Image back = comp::read(path);
            auto it = lossy.find(compression);
            const float half_step = std::string(type) == "half" ? 1e-3f : 0.f;
            const bool lossless_for_type = std::string(type) == "float" && std::string(compression).rfind("b44", 0) == 0;
            const float tolerance =
                it == lossy.end() || lossless_for_type ? half_step : std::max(it->second, half_step);
            EXPECT_LE(max_abs_error(img, back), tolerance);
            auto source = comp::open_band_source(path);
            Image band(source->display(), Box{});
            Image streamed(back.display(), back.data());
            for (int y0 = 0; y0 < 45; y0 += 7) {  // bands that straddle chunks
                band.reset_data_window(Box{0, y0, 67, std::min(45, y0 + 7)});
                source->read(band);
                for (int y = band.data().y0; y < band.data().y1; ++y)
                    for (int x = 0; x < 67; ++x) streamed.set(x, y, band.at(x, y));
            }
            EXPECT_TRUE(same_bits(streamed, back));
        }
}

TEST_F(Channels, OutputTypeFollowsTheInputs) {
    Image img = comp::test::solid_image(4, 4, {0.25f, 0.5f, 0.75f, 1.f});
    comp::WriteOptions wo;
    wo.data_type = "float";
    comp::write(img, file("float.exr"), wo);
    wo.data_type = "half";
    comp::write(img, file("half.exr"), wo);
    wo.data_type = "uint16";
    comp::write(img, file("sixteen.png"), wo);
    auto type_read = [&](const std::string& name) {
        comp::ReadReport r;
        comp::read(file(name), {}, r);
        return r.data_type;
    };
    EXPECT_EQ(type_read("float.exr"), "float");
    EXPECT_EQ(type_read("half.exr"), "half");
    EXPECT_EQ(type_read("sixteen.png"), "uint16");
    auto written = [&](const std::string& input, const std::string& output) {
        comp::ReadReport r;
        comp::read(file(input), {}, r);
        comp::WriteOptions o;
        comp::follow_inputs(o, {r});
        comp::WriteReport w;
        comp::write(img, file(output), o, w);
        return w.data_type;
    };
    EXPECT_EQ(written("float.exr", "a.exr"), "float");
    EXPECT_EQ(written("half.exr", "b.exr"), "half");
    EXPECT_EQ(written("sixteen.png", "c.png"), "uint16");
    EXPECT_EQ(written("sixteen.png", "d.exr"), "half");
    EXPECT_EQ(written("float.exr", "e.png"), "uint8");  // PNG has no float: its natural type
    EXPECT_EQ(written("float.exr", "f.tif"), "float");
    EXPECT_EQ(type_read("a.exr"), "float");
    // A render counts as float; the widest input wins.
    comp::ReadReport rendered, eight;
    rendered.data_type = "float";
    eight.data_type = "uint8";
    comp::WriteOptions o;
    comp::follow_inputs(o, {eight, rendered});
    EXPECT_EQ(o.input_data_type, "float");
}

// The PNG codec (libspng) and the OpenImageIO writer (TIFF) count losses by one rule
// (count_clamped on the straight values stored), on the cases where the rule matters:
// emissive colour at alpha 0 (stored as 0, not clamped), alpha above 1, NaN.
TEST_F(Channels, TheCodecAndOpenImageIOWritersCountClampedValuesAlike) {
    Image img = comp::test::solid_image(4, 2, {0.5f, 0.5f, 0.5f, 1.f});
    img.pixel(0, 0)[0] = 2.f, img.pixel(0, 0)[3] = 0.f;  // emissive, alpha 0
    img.pixel(1, 0)[3] = 1.5f;                            // alpha above 1
    img.pixel(2, 0)[1] = std::numeric_limits<float>::quiet_NaN();
    img.pixel(3, 0)[2] = -0.5f;
    comp::WriteOptions wo;
    wo.data_type = "uint8";
    comp::WriteReport png, tif;
    comp::write(img, file("c.png"), wo, png);
    comp::write(img, file("c.tif"), wo, tif);
    EXPECT_EQ(png.clamped, 3);  // alpha 1.5, the NaN, -0.5 / 1
    EXPECT_EQ(png.clamped, tif.clamped);
}

TEST_F(Channels, WhatAnOutputLosesIsCountedAndStrictRefusesIt) {
    Image img = comp::test::solid_image(4, 2, {1e5f, 0.5f, -0.25f, 1.f});
    comp::WriteOptions wo;
    comp::WriteReport r;
    comp::write(img, file("out.png"), wo, r);
    EXPECT_EQ(r.clamped, 16);  // R above 1 and B below 0 at 8 pixels
    EXPECT_NE(r.losses().find("16 values outside [0, 1]"), std::string::npos) << r.losses();
    comp::write(img, file("out.exr"), wo, r);
    EXPECT_EQ(r.half_overflow, 8);
    wo.data_type = "float";
    comp::write(img, file("float.exr"), wo, r);
    EXPECT_EQ(r.losses(), "");
    // Streamed EXR output counts the same.
    wo.data_type = "";
    auto sink = comp::open_band_sink(file("band.exr"), img.display(), img.data(), wo);
    sink->write(img);
    sink->commit();
    EXPECT_EQ(sink->report().half_overflow, 8);

    wo.strict = true;
    EXPECT_THROW(comp::write(img, file("strict.png"), wo), comp::IoError);
    EXPECT_THROW(comp::write(img, file("strict.exr"), wo), comp::IoError);
    auto strict_sink = comp::open_band_sink(file("strict-band.exr"), img.display(), img.data(), wo);
    strict_sink->write(img);
    EXPECT_THROW(strict_sink->commit(), comp::IoError);
    for (const char* f : {"strict.png", "strict.exr", "strict-band.exr"})
        EXPECT_FALSE(std::filesystem::exists(file(f))) << f;
    wo.data_type = "uint16";
    EXPECT_THROW(comp::write(comp::test::solid_image(2, 2, {0.5f, 0.5f, 0.5f, 1.f}), file("x.jpg"), wo), comp::IoError);
}

TEST_F(Channels, GreyAndRgbInputsWriteGreyAndRgbAgain) {
    auto channels_of = [&](const std::string& name) {
        comp::ReadReport r;
        comp::read(file(name), {}, r);
        return r.channels.size();
    };
    comp::WriteOptions grey;
    grey.inputs_grey = true;
    grey.inputs_alpha = false;
    comp::write(comp::test::solid_image(4, 4, {0.5f, 0.5f, 0.5f, 1.f}), file("grey.png"), grey);
    EXPECT_EQ(channels_of("grey.png"), 1u);
    comp::ReadReport r;
    comp::read(file("grey.png"), {}, r);
    EXPECT_EQ(r.colour_channels, 1);
    EXPECT_FALSE(r.had_alpha);
    // Alpha below 1 somewhere is information to keep; so is colour that is not grey.
    comp::write(comp::test::solid_image(4, 4, {0.25f, 0.25f, 0.25f, 0.5f}), file("grey-alpha.png"), grey);
    EXPECT_EQ(channels_of("grey-alpha.png"), 2u);
    comp::write(comp::test::solid_image(4, 4, {0.5f, 0.25f, 0.5f, 1.f}), file("colour.png"), grey);
    EXPECT_EQ(channels_of("colour.png"), 3u);
    // A data window smaller than the frame leaves transparent pixels: alpha is kept.
    comp::write(comp::test::solid_image(Box{0, 0, 4, 4}, Box{0, 0, 2, 4}, {0.5f, 0.5f, 0.5f, 1.f}), file("part.png"),
                grey);
    EXPECT_EQ(channels_of("part.png"), 2u);
    grey.force_rgba = true;
    comp::write(comp::test::solid_image(4, 4, {0.5f, 0.5f, 0.5f, 1.f}), file("rgba.png"), grey);
    EXPECT_EQ(channels_of("rgba.png"), 4u);
}

// ------------------------------------------------------------------------- the command

TEST_F(Channels, CommandChoosesLayersAndPartsAndSaysWhichPart) {
    write_layers(file("beauty.exr"), aov_planes);
    auto r = comp({"-e", "D over A", "A=beauty.exr", "D=beauty.exr", "--layer", "D=diffuse", "-o", "out.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::ReadOptions diffuse;
    diffuse.layer = "diffuse";
    const Image d = comp::read(file("beauty.exr"), diffuse);
    EXPECT_NEAR(comp::read(file("out.exr")).at(3, 2)[0], d.at(3, 2)[0] + (1 - d.at(3, 2)[3]) * plane_value(aov_planes[0], 3, 2), 1e-6);
    r = comp({"-e", "load(\"beauty.exr\", layer=\"specular\")", "-o", "spec.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::ReadOptions specular;
    specular.layer = "specular";
    EXPECT_TRUE(same_bits(comp::read(file("spec.exr")), comp::read(file("beauty.exr"), specular)));
    r = comp({"-e", "A", "A=beauty.exr", "--layer", "B=diffuse", "-o", "x.exr"});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("'B' is not a bound input"), std::string::npos) << r.err;

    const std::vector<Plane> rgb = {{"R", 0.1f}, {"G", 0.2f}, {"B", 0.3f}};
    write_parts(file("stereo.exr"), {{"left", rgb}, {"right", rgb}});
    r = comp({"-e", "A", "A=stereo.exr", "-o", "s.exr"});
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("say which"), std::string::npos) << r.err;
    r = comp({"-e", "A", "A=stereo.exr", "--part", "A=right", "-o", "s.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    write_parts(file("parts.exr"), {{"depth", {{"Z", 5.f}}}, {"beauty", rgb}});
    r = comp({"-v", "-e", "A", "A=parts.exr", "-o", "p.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("read part 1 ('beauty') of 2"), std::string::npos) << r.err;
}

TEST_F(Channels, CommandKeepsFloatAndReadsDwa) {
    Image img = comp::test::solid_image(16, 8, {1e5f, 0.5f, 0.25f, 1.f});
    comp::WriteOptions f;
    f.data_type = "float";
    comp::write(img, file("float.exr"), f);
    auto r = comp({"-e", "A", "A=float.exr", "-o", "out.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_TRUE(same_bits(comp::read(file("out.exr")), img));  // float in, float out: 1e5 kept
    // Saved intermediates follow the inputs too (the whole-frame path).
    r = comp({"-e", "B = A; B", "A=float.exr", "--save", "B=saved.exr", "-o", "out2.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(file("saved.exr")), img));
    // Half asked for: the overflow is said once, or refused with --strict.
    r = comp({"-e", "A", "A=float.exr", "--data-type", "half", "-o", "half.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("128 values beyond half's range"), std::string::npos) << r.err;
    r = comp({"-e", "A", "A=float.exr", "--data-type", "half", "--strict", "-o", "strict.exr"});
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(file("strict.exr")));
    // DWAA written by comp and read back by comp.
    r = comp({"-e", "A", "A=float.exr", "--compression", "dwaa", "-o", "dwa.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    r = comp({"-e", "A", "A=dwa.exr", "-o", "back.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_LE(max_abs_error(comp::read(file("back.exr")), comp::read(file("dwa.exr"))), 0.f);
}

TEST_F(Channels, CommandWarnsOfNanAndInfReadAndStrictRefuses) {
    Image img = comp::test::solid_image(4, 4, {0.5f, 0.5f, 0.5f, 1.f});
    img.set(1, 1, {std::numeric_limits<float>::quiet_NaN(), 0.f, std::numeric_limits<float>::infinity(), 1.f});
    comp::write(img, file("nan.exr"));
    for (const char* save : {"", "--save"}) {
        SCOPED_TRACE(save);
        std::vector<std::string> args = {"-e", "B = A; B", "A=nan.exr", "-o", "out.exr"};
        if (*save) args.insert(args.end(), {"--save", "B=b.exr"});
        auto r = comp(args);
        ASSERT_EQ(r.status, 0) << r.err;
        EXPECT_NE(r.err.find("input A (nan.exr): 2 NaN/Inf values"), std::string::npos) << r.err;
        std::filesystem::remove(file("out.exr"));
        args.push_back("--strict");
        r = comp(args);
        EXPECT_EQ(r.status, 1) << r.err;
        EXPECT_FALSE(std::filesystem::exists(file("out.exr")));
    }
    auto r = comp({"-e", "load(\"nan.exr\")", "-o", "loaded.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("input a load() or render(): 2 NaN/Inf values"), std::string::npos) << r.err;
}

TEST_F(Channels, CommandWritesRgbPngForRgbPngAndRgbaOnRequest) {
    comp::WriteOptions rgb;
    rgb.inputs_alpha = false;
    comp::write(comp::test::solid_image(4, 4, {0.5f, 0.25f, 0.75f, 1.f}), file("rgb.png"), rgb);
    auto channels_of = [&](const std::string& name) {
        comp::ReadReport r;
        comp::read(file(name), {}, r);
        return r.channels.size();
    };
    ASSERT_EQ(channels_of("rgb.png"), 3u);
    auto r = comp({"-e", "darken(A, 0.5)", "A=rgb.png", "-o", "out.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(channels_of("out.png"), 3u);
    r = comp({"-e", "dissolve(A, 0.5)", "A=rgb.png", "-o", "half-alpha.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(channels_of("half-alpha.png"), 4u);  // the result has alpha to add
    r = comp({"-e", "A", "A=rgb.png", "--rgba", "-o", "rgba.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(channels_of("rgba.png"), 4u);
    // A 16-bit grey PNG stays a 16-bit grey PNG.
    comp::WriteOptions grey;
    grey.inputs_grey = true;
    grey.inputs_alpha = false;
    grey.data_type = "uint16";
    comp::write(comp::test::solid_image(4, 4, {0.5f, 0.5f, 0.5f, 1.f}), file("grey16.png"), grey);
    r = comp({"-e", "darken(A, 0.5)", "A=grey16.png", "-o", "grey-out.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::ReadReport report;
    comp::read(file("grey-out.png"), {}, report);
    EXPECT_EQ(report.channels.size(), 1u);
    EXPECT_EQ(report.data_type, "uint16");
}

}  // namespace

namespace {

// --quality is JPEG's: a low quality gives a smaller file of a noisy frame; out of range
// is a usage error (exit 2) and writes nothing.
TEST_F(Channels, CommandJpegQualityOption) {
    std::mt19937 rng(5);
    comp::write(comp::test::random_image(rng, comp::Box{0, 0, 64, 64}, comp::Box{0, 0, 64, 64}), file("noise.exr"));
    auto r = comp({"-e", "A", "A=noise.exr", "--quality", "10", "-o", "q10.jpg"});
    ASSERT_EQ(r.status, 0) << r.err;
    r = comp({"-e", "A", "A=noise.exr", "--quality", "95", "-o", "q95.jpg"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_LT(std::filesystem::file_size(file("q10.jpg")), std::filesystem::file_size(file("q95.jpg")));
    r = comp({"-e", "A", "A=noise.exr", "--quality", "0", "-o", "q0.jpg"});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(std::filesystem::exists(file("q0.jpg")));
}

}  // namespace

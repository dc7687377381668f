// A render's EXR through comp keeps what its header says about the picture — timecode,
// frames per second, worldToCamera/worldToNDC, chromaticities, owner, comments — as
// oiiotool does in a pass-through, checked with OpenImageIO (the reader a pipeline would
// use). The metadata follows the input the result passes through (comp/pass_through.h):
// B of `A over B`, A of `A in B`.
#include <ImfChannelList.h>
#include <ImfChromaticitiesAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfRationalAttribute.h>
#include <ImfStandardAttributes.h>
#include <ImfTimeCodeAttribute.h>
#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/graph.h"
#include "comp/io.h"
#include "comp/pass_through.h"
#include "support/files.h"

namespace {

constexpr int W = 8, H = 4;

// The value a render gives channel `c` at (x, y): distinct per channel and pixel, exact in half.
float aov_value(int c, int x, int y) { return 0.125f * float(c + 1) + 0.0625f * float(x) + float(y); }

// The channels of a render: RGBA float, diffuse float, specular half, a normal in uint,
// Z float.
const std::vector<std::pair<std::string, Imf::PixelType>>& render_channels() {
    static const std::vector<std::pair<std::string, Imf::PixelType>> c = {
        {"R", Imf::FLOAT},          {"G", Imf::FLOAT},          {"B", Imf::FLOAT},          {"A", Imf::FLOAT},
        {"diffuse.R", Imf::FLOAT},  {"diffuse.G", Imf::FLOAT},  {"diffuse.B", Imf::FLOAT},  {"specular.R", Imf::HALF},
        {"specular.G", Imf::HALF},  {"specular.B", Imf::HALF},  {"id", Imf::UINT},          {"Z", Imf::FLOAT}};
    return c;
}

// An AOV EXR as a renderer writes it: RGBA (colour `value`, alpha 1) + diffuse.* +
// specular.* + an id + Z, with the attributes a renderer writes, over data window `data`
// of an W x H frame.
void write_render(const std::string& path, const std::string& owner, float value, Imath::Box2i data = {{0, 0}, {W - 1, H - 1}}) {
    Imf::Header h(Imath::Box2i({0, 0}, {W - 1, H - 1}), data);
    for (const auto& [c, t] : render_channels()) h.channels().insert(c, Imf::Channel(t));
    Imf::addTimeCode(h, Imf::TimeCode(1, 2, 3, 4));
    Imf::addFramesPerSecond(h, Imf::Rational(24000, 1001));
    Imf::addWorldToCamera(h, Imath::M44f(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1));
    Imf::addWorldToNDC(h, Imath::M44f(2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1));
    Imf::addChromaticities(h, Imf::Chromaticities(Imath::V2f(0.713f, 0.293f), Imath::V2f(0.165f, 0.830f),
                                                  Imath::V2f(0.128f, 0.044f), Imath::V2f(0.32168f, 0.33767f)));
    Imf::addOwner(h, owner);
    Imf::addComments(h, "lighting v12");
    const int w = data.max.x - data.min.x + 1, n = w * (data.max.y - data.min.y + 1);
    const auto& channels = render_channels();
    std::vector<std::vector<float>> f(channels.size(), std::vector<float>(n));
    std::vector<std::vector<Imath::half>> hv(channels.size(), std::vector<Imath::half>(n));
    std::vector<std::vector<unsigned>> u(channels.size(), std::vector<unsigned>(n));
    Imf::FrameBuffer fb;
    for (std::size_t c = 0; c < channels.size(); ++c) {
        for (int i = 0; i < n; ++i) {
            const int x = data.min.x + i % w, y = data.min.y + i / w;
            const float v = c < 3 ? value : c == 3 ? 1.f : aov_value(int(c), x, y);
            f[c][i] = v;
            hv[c][i] = Imath::half(v);
            u[c][i] = unsigned(v * 16);
        }
        const auto t = channels[c].second;
        char* p = t == Imf::FLOAT ? reinterpret_cast<char*>(f[c].data())
                  : t == Imf::HALF ? reinterpret_cast<char*>(hv[c].data())
                                   : reinterpret_cast<char*>(u[c].data());
        const std::size_t ts = t == Imf::HALF ? 2 : 4;
        fb.insert(channels[c].first, Imf::Slice(t, p - (data.min.x + std::ptrdiff_t(data.min.y) * w) * std::ptrdiff_t(ts), ts, ts * w));
    }
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(data.max.y - data.min.y + 1);
}

// What OpenImageIO reads of a file: each channel's name, type and values (as float) over
// the W x H frame, 0 outside the data window.
struct Channels {
    std::map<std::string, std::string> type;
    std::map<std::string, std::vector<float>> values;
    std::vector<bool> stored;  // per pixel of the frame: inside the data window
};

Channels read_channels(const std::string& path) {
    Channels out;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return out;
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<float> px(std::size_t(spec.image_pixels()) * spec.nchannels);
    out.stored.assign(W * H, false);
    for (int y = spec.y; y < spec.y + spec.height; ++y)
        for (int x = spec.x; x < spec.x + spec.width; ++x)
            if (x >= 0 && x < W && y >= 0 && y < H) out.stored[y * W + x] = true;
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) << in->geterror();
    for (int c = 0; c < spec.nchannels; ++c) {
        const std::string& name = spec.channelnames[c];
        out.type[name] = spec.channelformat(c).c_str();
        std::vector<float>& v = out.values[name];
        v.assign(W * H, 0.f);
        for (int y = 0; y < spec.height; ++y)
            for (int x = 0; x < spec.width; ++x) {
                const int fx = x + spec.x, fy = y + spec.y;
                if (fx >= 0 && fx < W && fy >= 0 && fy < H)
                    v[fy * W + fx] = px[(std::size_t(y) * spec.width + x) * spec.nchannels + c];
            }
    }
    return out;
}

// Every channel of the render besides RGBA holds what it held, at (x - dx, y - dy), with its
// own type (Z as float), where `present` says.
void expect_layers_kept(const std::string& path, int dx = 0, int dy = 0) {
    const Channels got = read_channels(path);
    const auto& channels = render_channels();
    for (std::size_t c = 4; c < channels.size(); ++c) {
        const std::string& name = channels[c].first;
        ASSERT_TRUE(got.values.count(name)) << path << " has no " << name;
        const char* type = channels[c].second == Imf::HALF ? "half" : channels[c].second == Imf::UINT ? "uint" : "float";
        EXPECT_EQ(got.type.at(name), type) << name;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const bool in = x - dx >= 0 && x - dx < W && y - dy >= 0 && y - dy < H;
                float want = in ? aov_value(int(c), x - dx, y - dy) : 0.f;
                // OpenImageIO reads uint as normalized: v / (2^32 - 1).
                if (channels[c].second == Imf::UINT) want = float(double(unsigned(want * 16)) / 4294967295.0);
                // Z outside the data window is "nothing there" however a reader fills it.
                if (name == "Z" && !in && !got.stored[y * W + x]) continue;
                if (name == "Z" && !in) want = std::numeric_limits<float>::infinity();
                EXPECT_FLOAT_EQ(got.values.at(name)[y * W + x], want) << path << " " << name << " at " << x << "," << y;
            }
    }
}

// The attributes OpenImageIO reads for the six EXR attributes, as text.
std::vector<std::string> picture_attributes(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return {};
    std::vector<std::string> out;
    for (const char* name : {"smpte:TimeCode", "FramesPerSecond", "worldtocamera", "worldtoNDC", "chromaticities",
                             "Copyright", "ImageDescription"}) {
        const OIIO::ParamValue* p = in->spec().find_attribute(name);
        out.push_back(std::string(name) + " = " + (p ? p->get_string() : std::string("(missing)")));
    }
    return out;
}

class PassThrough : public ::testing::Test {
  protected:
    comp::test::TempDir dir{"comp_passthrough"};
    std::string file(const std::string& n) const { return dir.file(n); }
};

TEST_F(PassThrough, CompositeKeepsTheBackgroundsMetadataStreamedAndWhole) {
    write_render(file("plate.exr"), "plate dept", 0.5f);
    write_render(file("fg.exr"), "fg dept", 0.25f);
    const std::vector<std::string> plate = picture_attributes(file("plate.exr"));
    for (const auto& a : plate) EXPECT_EQ(a.find("(missing)"), std::string::npos) << a;
    // Streamed (no --save) and whole (--save) frames keep the same.
    auto r = comp::test::run_comp({"-e", "A over B", "A=fg.exr", "B=plate.exr", "-o", "out.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(picture_attributes(file("out.exr")), plate);
    r = comp::test::run_comp({"-e", "C = A over B; C", "A=fg.exr", "B=plate.exr", "--save", "C=saved.exr", "-o",
                              "out2.exr"},
                             dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(picture_attributes(file("out2.exr")), plate);
    EXPECT_EQ(picture_attributes(file("saved.exr")), plate);
    // `A in B` is A's colour: A's metadata.
    r = comp::test::run_comp({"-e", "A in B", "A=fg.exr", "B=plate.exr", "-o", "in.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(picture_attributes(file("in.exr")), picture_attributes(file("fg.exr")));
}

TEST_F(PassThrough, TheRuleFollowsBUnlessItsFactorIsZero) {
    comp::Image a(4, 4), b(4, 4);
    comp::Graph g;
    const comp::NodeId na = g.input(a, "A"), nb = g.input(b, "B");
    EXPECT_EQ(comp::pass_through_input(g, g.binary(comp::BinaryOp::Over, na, nb)), &b);
    EXPECT_EQ(comp::pass_through_input(g, g.binary(comp::BinaryOp::Plus, na, nb)), &b);
    EXPECT_EQ(comp::pass_through_input(g, g.binary(comp::BinaryOp::In, na, nb)), &a);
    EXPECT_EQ(comp::pass_through_input(g, g.binary(comp::BinaryOp::Out, na, nb)), &a);
    EXPECT_EQ(comp::pass_through_input(g, g.unary(comp::UnaryOp::Darken, nb, 0.5f)), &b);
    EXPECT_EQ(comp::pass_through_input(g, g.clear()), nullptr);
}

TEST_F(PassThrough, LibraryWriteKeepsTheMetadataItIsGiven) {
    write_render(file("plate.exr"), "plate dept", 0.5f);
    comp::ReadReport report;
    const comp::Image img = comp::read(file("plate.exr"), {}, report);
    ASSERT_FALSE(report.metadata.empty());
    comp::WriteOptions wo;
    wo.metadata = report.metadata;
    wo.compression = "piz";  // comp's own choices win over the input's layout
    comp::write(img, file("copy.exr"), wo);
    EXPECT_EQ(picture_attributes(file("copy.exr")), picture_attributes(file("plate.exr")));
    auto in = OIIO::ImageInput::open(file("copy.exr"));
    ASSERT_TRUE(in);
    EXPECT_EQ(in->spec().get_string_attribute("compression"), "piz");
}

// The issue's end-to-end job: an AOV EXR through a pass-through and through `A over B` (B
// the AOV file) keeps every layer, Z and the metadata, each layer in its own type, streamed
// and whole, checked with OpenImageIO.
TEST_F(PassThrough, AnAovRenderKeepsEveryLayerZAndMetadata) {
    write_render(file("beauty.exr"), "render dept", 0.5f);
    write_render(file("fg.exr"), "fg dept", 0.25f, Imath::Box2i({2, 1}, {5, 2}));
    const std::vector<std::string> beauty = picture_attributes(file("beauty.exr"));
    for (const auto& [name, args] : std::vector<std::pair<std::string, std::vector<std::string>>>{
             {"pass.exr", {"-e", "B", "B=beauty.exr", "-o", "pass.exr"}},
             {"over.exr", {"-e", "A over B", "A=fg.exr", "B=beauty.exr", "-o", "over.exr"}},
             {"whole.exr", {"-e", "C = A over B; C", "A=fg.exr", "B=beauty.exr", "--save", "C=saved.exr", "-o", "whole.exr"}},
             {"half.exr", {"-e", "A over B", "A=fg.exr", "B=beauty.exr", "--data-type", "half", "-o", "half.exr"}},
         }) {
        SCOPED_TRACE(name);
        auto r = comp::test::run_comp(args, dir.path());
        ASSERT_EQ(r.status, 0) << r.err;
        EXPECT_EQ(r.err, "");
        expect_layers_kept(file(name));
        EXPECT_EQ(picture_attributes(file(name)), beauty);
    }
    expect_layers_kept(file("saved.exr"));
    // The composite's colour is A over B's; the layers are B's.
    const Channels over = read_channels(file("over.exr"));
    EXPECT_FLOAT_EQ(over.values.at("R")[1 * W + 2], 0.25f);
    EXPECT_FLOAT_EQ(over.values.at("R")[0], 0.5f);
}

TEST_F(PassThrough, PlacementMovesTheLayersAndZWithTheColour) {
    write_render(file("beauty.exr"), "render dept", 0.5f);
    auto r = comp::test::run_comp({"-e", "translate(B, 2, 1)", "B=beauty.exr", "-o", "moved.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    expect_layers_kept(file("moved.exr"), 2, 1);
}

// The result of `A in B` is A's colour, so A's layers pass; a PNG output cannot hold them
// and says so; a resampled result drops them and says so.
TEST_F(PassThrough, DroppedLayersAreSaidOnStderr) {
    write_render(file("beauty.exr"), "render dept", 0.5f);
    auto r = comp::test::run_comp({"-e", "B", "B=beauty.exr", "-o", "out.png"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("Z and 7 other channel(s) of beauty.exr (diffuse.B, diffuse.G, diffuse.R, id, ...)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not written: .png stores colour and alpha only"), std::string::npos) << r.err;
    r = comp::test::run_comp({"-e", "reformat(B, 4, 2)", "B=beauty.exr", "-o", "small.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("resampled colour"), std::string::npos) << r.err;
    EXPECT_FALSE(read_channels(file("small.exr")).values.count("diffuse.R"));
}

// The library: read() says where the other channels are, Graph::evaluate carries Z,
// placed_channels() and write() copy the layers.
TEST_F(PassThrough, LibraryCarriesZAndCopiesTheLayers) {
    write_render(file("beauty.exr"), "render dept", 0.5f);
    comp::ReadReport report;
    const comp::Image b = comp::read(file("beauty.exr"), {}, report);
    ASSERT_TRUE(b.has_depth());
    EXPECT_EQ(report.other_channels.names,
              (std::vector<std::string>{"diffuse.B", "diffuse.G", "diffuse.R", "id", "specular.B", "specular.G", "specular.R"}));
    comp::Image a(comp::Box{0, 0, W, H}, comp::Box{0, 0, 2, 2});
    comp::Graph g;
    const comp::NodeId root = g.binary(comp::BinaryOp::Over, g.input(a, "A"), g.input(b, "B"));
    const comp::Image out = g.evaluate(root);
    ASSERT_TRUE(out.has_depth());
    EXPECT_EQ(out.depth_at(3, 2), b.depth_at(3, 2));
    comp::WriteOptions wo;
    wo.metadata = report.metadata;
    wo.other_channels = comp::placed_channels(comp::pass_through(g, root), &b, report.other_channels);
    comp::WriteReport wr;
    comp::write(out, file("lib.exr"), wo, wr);
    EXPECT_TRUE(wr.depth);
    EXPECT_EQ(wr.other_channels.size(), 7u);
    expect_layers_kept(file("lib.exr"));
    EXPECT_EQ(picture_attributes(file("lib.exr")), picture_attributes(file("beauty.exr")));
    // A changed input is refused rather than mixed with another picture's layers.
    write_render(file("beauty.exr"), "render dept", 0.75f);
    EXPECT_THROW(comp::write(out, file("lib2.exr"), wo), comp::IoError);
}

// The rasterizer's depth pass carries its Z to the output (docs/scene-format.md): a square
// at eye distance 3 in an ortho view, +inf around it; streamed and whole alike.
TEST_F(PassThrough, TheDepthPassWritesZ) {
    comp::test::write_text(file("square.json"), R"({
      "image": {"width": 8, "height": 4},
      "camera": {"ortho": {"left": 0, "right": 8, "bottom": 0, "top": 4, "near": -10, "far": 10}},
      "objects": [{"name": "Sq", "type": "rect2d", "left": 2, "right": 6, "bottom": 0, "top": 4,
                   "color": [1, 1, 1, 1], "transform": [{"translate": [0, 0, -3]}]}]})");
    for (const char* save : {"", "--save"}) {
        SCOPED_TRACE(save);
        std::vector<std::string> args = {"-e", "D = render(\"square.json\", pass=\"depth\"); D", "-o", "z.exr"};
        if (*save) args.insert(args.end(), {"--save", "D=d.exr"});
        auto r = comp::test::run_comp(args, dir.path());
        ASSERT_EQ(r.status, 0) << r.err;
        const Channels got = read_channels(file("z.exr"));
        ASSERT_TRUE(got.values.count("Z"));
        EXPECT_EQ(got.type.at("Z"), "float");
        for (int x = 0; x < W; ++x) {
            if (!got.stored[x]) continue;
            EXPECT_EQ(got.values.at("Z")[x], x >= 2 && x < 6 ? 3.f : std::numeric_limits<float>::infinity()) << x;
        }
    }
}

// With --layer, the layer read is the colour and the main R, G, B, A give way to the
// output's own: the rest (specular.*, id) pass, and the main Z is the layer's.
TEST_F(PassThrough, ALayerReadLeavesTheOtherLayersToPass) {
    write_render(file("beauty.exr"), "render dept", 0.5f);
    comp::ReadOptions ro;
    ro.layer = "diffuse";
    comp::ReadReport report;
    const comp::Image d = comp::read(file("beauty.exr"), ro, report);
    EXPECT_TRUE(d.has_depth());
    EXPECT_EQ(report.other_channels.names, (std::vector<std::string>{"id", "specular.B", "specular.G", "specular.R"}));
    auto r = comp::test::run_comp({"-e", "D", "D=beauty.exr", "--layer", "D=diffuse", "-o", "d.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const Channels got = read_channels(file("d.exr"));
    EXPECT_FALSE(got.values.count("diffuse.R"));
    EXPECT_TRUE(got.values.count("specular.G"));
    EXPECT_TRUE(got.values.count("Z"));
    EXPECT_FLOAT_EQ(got.values.at("R")[3], aov_value(4, 3, 0));  // diffuse.R, the colour read
}

}  // namespace

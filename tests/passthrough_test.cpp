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
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/io.h"
#include "comp/pass_through.h"
#include "support/files.h"

namespace {

constexpr int W = 8, H = 4;

// An RGBA EXR with a diffuse AOV and the attributes a renderer writes.
void write_render(const std::string& path, const std::string& owner, float value) {
    Imf::Header h(W, H);
    for (const char* c : {"R", "G", "B", "A", "diffuse.R", "diffuse.G", "diffuse.B"})
        h.channels().insert(c, Imf::Channel(Imf::FLOAT));
    Imf::addTimeCode(h, Imf::TimeCode(1, 2, 3, 4));
    Imf::addFramesPerSecond(h, Imf::Rational(24000, 1001));
    Imf::addWorldToCamera(h, Imath::M44f(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1));
    Imf::addWorldToNDC(h, Imath::M44f(2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1));
    Imf::addChromaticities(h, Imf::Chromaticities(Imath::V2f(0.713f, 0.293f), Imath::V2f(0.165f, 0.830f),
                                                  Imath::V2f(0.128f, 0.044f), Imath::V2f(0.32168f, 0.33767f)));
    Imf::addOwner(h, owner);
    Imf::addComments(h, "lighting v12");
    std::vector<float> px(W * H, value);
    Imf::FrameBuffer fb;
    for (const char* c : {"R", "G", "B", "A", "diffuse.R", "diffuse.G", "diffuse.B"})
        fb.insert(c, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data()), sizeof(float), sizeof(float) * W));
    Imf::OutputFile out(path.c_str(), h);
    out.setFrameBuffer(fb);
    out.writePixels(H);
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

}  // namespace

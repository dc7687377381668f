// Studio OpenColorIO configs ($OCIO): the working space is the scene_linear role, integer
// files default to the matte_paint / color_picking / texture_paint roles, OCIO v2 file rules
// come first, and a config that says nothing gives an error listing its spaces. The configs
// are written by the tests; the ACES-style one (ACEScg working space, an sRGB display) is
// built from OpenColorIO's built-in transforms, which Debian 12's OCIO 2.1 has.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "comp/error.h"
#include "comp/io.h"
#include "support/files.h"

namespace {

using comp::test::TempDir;
using comp::test::write_text;

// colour spaces: ACES2065-1 (reference), ACEScg, "sRGB - Texture", Raw; no space is named
// "sRGB" or "linear", as in the ACES configs studios use.
const char* const aces_colorspaces = R"(
colorspaces:
  - !<ColorSpace>
    name: ACES2065-1
    encoding: scene-linear
  - !<ColorSpace>
    name: ACEScg
    aliases: [lin_ap1]
    encoding: scene-linear
    to_scene_reference: !<BuiltinTransform> {style: ACEScg_to_ACES2065-1}
  - !<ColorSpace>
    name: sRGB - Texture
    encoding: sdr-video
    from_scene_reference: !<GroupTransform>
      children:
        - !<BuiltinTransform> {style: "UTILITY - ACES-AP0_to_CIE-XYZ-D65_BFD"}
        - !<BuiltinTransform> {style: "DISPLAY - CIE-XYZ-D65_to_sRGB"}
  - !<ColorSpace>
    name: Raw
    isdata: true
)";

std::string aces_config(const std::string& roles, const std::string& file_rules = "  - !<Rule> {name: Default, colorspace: default}\n") {
    return std::string("ocio_profile_version: 2\n\nroles:\n  default: ACES2065-1\n  data: Raw\n") + roles +
           "\nfile_rules:\n" + file_rules +
           "\ndisplays:\n  sRGB:\n    - !<View> {name: Standard, colorspace: sRGB - Texture}\n"
           "active_displays: []\nactive_views: []\n" +
           aces_colorspaces;
}

const std::string studio_roles = "  scene_linear: ACEScg\n  matte_paint: sRGB - Texture\n  color_picking: sRGB - Texture\n";

// Linear Rec.709 to ACEScg (AP1, Bradford-adapted D65 -> ACES white), the matrix the ACES
// configs use, to the precision that matters for an 8-bit value.
void rec709_to_acescg(const float in[3], double out[3]) {
    static const double m[3][3] = {{0.6130974, 0.3395231, 0.0473795},
                                   {0.0701937, 0.9163539, 0.0134524},
                                   {0.0206156, 0.1095698, 0.8698151}};
    for (int r = 0; r < 3; ++r) out[r] = m[r][0] * in[0] + m[r][1] * in[1] + m[r][2] * in[2];
}

class ColourConfig : public ::testing::Test {
  protected:
    TempDir dir{"comp_colour_config"};
    void TearDown() override {
        if (HasFailure()) dir.keep();
        unsetenv("OCIO");
    }
    void use(const std::string& config_text) {
        const std::string path = dir.file("config.ocio");
        write_text(path, config_text);
        setenv("OCIO", path.c_str(), 1);
    }
    // A 2x1 PNG: an opaque orange, and a half-transparent blue, written under the built-in config.
    std::string write_png(const std::string& name) {
        comp::Image im(comp::Box{0, 0, 2, 1}, comp::Box{0, 0, 2, 1});
        im.set(0, 0, {0.8f, 0.3f, 0.05f, 1.f});
        im.set(1, 0, {0.05f, 0.1f, 0.4f, 0.5f});
        const std::string path = dir.file(name);
        comp::write(im, path);
        return path;
    }
};

TEST_F(ColourConfig, IntegerFilesReadInTheMattePaintRoleIntoTheSceneLinearRole) {
    const std::string png = write_png("in.png");
    const comp::Image builtin = comp::read(png);  // linear Rec.709
    use(aces_config(studio_roles));
    comp::ReadReport report;
    const comp::Image acescg = comp::read(png, {}, report);
    EXPECT_EQ(report.colorspace, "sRGB - Texture");
    for (int x = 0; x < 2; ++x) {
        const comp::Pixel p = builtin.at(x, 0), q = acescg.at(x, 0);
        const float unpremultiplied[3] = {p[0] / p[3], p[1] / p[3], p[2] / p[3]};
        double expected[3];
        rec709_to_acescg(unpremultiplied, expected);
        EXPECT_NEAR(q[0], expected[0] * p[3], 2e-4) << x;
        EXPECT_NEAR(q[1], expected[1] * p[3], 2e-4) << x;
        EXPECT_NEAR(q[2], expected[2] * p[3], 2e-4) << x;
        EXPECT_EQ(q[3], p[3]);
    }
}

TEST_F(ColourConfig, EightBitCodesSurviveAReadAndWriteThroughTheWorkingSpace) {
    const std::string png = write_png("in.png");
    use(aces_config(studio_roles));
    comp::write(comp::read(png), dir.file("out.png"));
    unsetenv("OCIO");
    const comp::Image a = comp::read(png), b = comp::read(dir.file("out.png"));
    for (int x = 0; x < 2; ++x) {
        EXPECT_EQ(a.at(x, 0)[0], b.at(x, 0)[0]) << x;
        EXPECT_EQ(a.at(x, 0)[1], b.at(x, 0)[1]) << x;
        EXPECT_EQ(a.at(x, 0)[2], b.at(x, 0)[2]) << x;
        EXPECT_EQ(a.at(x, 0)[3], b.at(x, 0)[3]) << x;
    }
}

TEST_F(ColourConfig, FloatFilesAreInTheWorkingSpace) {
    use(aces_config(studio_roles));
    comp::Image im(comp::Box{0, 0, 1, 1}, comp::Box{0, 0, 1, 1});
    im.set(0, 0, {0.25f, 2.f, 0.5f, 1.f});
    comp::WriteOptions wo;
    wo.data_type = "float";
    comp::write(im, dir.file("plate.exr"), wo);
    comp::ReadReport report;
    const comp::Image back = comp::read(dir.file("plate.exr"), {}, report);
    EXPECT_EQ(report.colorspace, "ACEScg");
    EXPECT_EQ(back.at(0, 0)[1], 2.f);  // no conversion: not even a rounding
}

TEST_F(ColourConfig, FileRulesComeFirst) {
    // *_lin.png files hold linear ACEScg; other PNGs fall to the matte_paint role.
    use(aces_config(studio_roles, "  - !<Rule> {name: LinearPng, pattern: \"*_lin\", extension: png, colorspace: ACEScg}\n"
                                  "  - !<Rule> {name: Default, colorspace: default}\n"));
    const std::string lin = write_png("plate_lin.png"), enc = write_png("plate.png");
    comp::ReadReport r1, r2;
    comp::read(lin, {}, r1);
    comp::read(enc, {}, r2);
    EXPECT_EQ(r1.colorspace, "ACEScg");
    EXPECT_EQ(r2.colorspace, "sRGB - Texture");
}

TEST_F(ColourConfig, AConfigWithoutAWorkingSpaceSaysSoAndListsItsSpaces) {
    use(aces_config("  matte_paint: sRGB - Texture\n"));
    comp::Image im(comp::Box{0, 0, 1, 1}, comp::Box{0, 0, 1, 1});
    try {
        comp::write(im, dir.file("out.exr"));
        FAIL() << "no error";
    } catch (const comp::Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("no scene_linear role"), std::string::npos) << m;
        EXPECT_NE(m.find("ACES2065-1, ACEScg, sRGB - Texture, Raw"), std::string::npos) << m;
        EXPECT_NE(m.find("config.ocio"), std::string::npos) << m;
    }
}

TEST_F(ColourConfig, AConfigWithNothingForIntegerFilesSaysSoAndListsItsSpaces) {
    const std::string png = write_png("in.png");
    use(aces_config("  scene_linear: ACEScg\n"));
    try {
        comp::read(png);
        FAIL() << "no error";
    } catch (const comp::IoError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("in.png"), std::string::npos) << m;
        EXPECT_NE(m.find("matte_paint"), std::string::npos) << m;
        EXPECT_NE(m.find("ACES2065-1, ACEScg, sRGB - Texture, Raw"), std::string::npos) << m;
    }
    // Naming the space is the way out.
    comp::ReadOptions ro;
    ro.colorspace = "sRGB - Texture";
    EXPECT_NO_THROW(comp::read(png, ro));
}

TEST_F(ColourConfig, BuiltInConfigsOfNewerOpenColorIOAreNamedAsSuch) {
    setenv("OCIO", "ocio://default", 1);
    try {
        comp::colorspaces();
        GTEST_SKIP() << "this OpenColorIO reads ocio:// configs";
    } catch (const comp::Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("OpenColorIO 2.2 or later"), std::string::npos) << m;
        EXPECT_NE(m.find("ocio://default"), std::string::npos) << m;
    }
}

// End to end through the command: an 8-bit logo over a float plate in ACEScg, written as
// EXR in ACEScg and as PNG in the matte_paint space, with nothing named on the command line.
TEST_F(ColourConfig, TheCommandCompositesInTheStudiosWorkingSpace) {
    comp::Image logo(comp::Box{0, 0, 2, 1}, comp::Box{0, 0, 2, 1});
    logo.set(0, 0, {0.8f, 0.3f, 0.05f, 1.f});  // built-in config: linear Rec.709
    logo.set(1, 0, {0.f, 0.f, 0.f, 0.f});
    comp::write(logo, dir.file("logo.png"));
    const comp::Pixel orange = comp::read(dir.file("logo.png")).at(0, 0);
    use(aces_config(studio_roles));
    comp::Image plate(comp::Box{0, 0, 2, 1}, comp::Box{0, 0, 2, 1});
    plate.set(0, 0, {0.1f, 0.1f, 0.1f, 1.f});
    plate.set(1, 0, {0.18f, 0.3f, 0.5f, 1.f});
    comp::WriteOptions wo;
    wo.data_type = "float";
    comp::write(plate, dir.file("plate.exr"), wo);

    auto r = comp::test::run_comp({"-e", "Logo over Plate", "Logo=logo.png", "Plate=plate.exr", "--data-type", "float", "-o", "out.exr"},
                                  dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const comp::Image out = comp::read(dir.file("out.exr"));
    const float rgb[3] = {orange[0], orange[1], orange[2]};
    double expected[3];
    rec709_to_acescg(rgb, expected);
    EXPECT_NEAR(out.at(0, 0)[0], expected[0], 2e-3);  // the logo covers the plate, in ACEScg
    EXPECT_NEAR(out.at(0, 0)[1], expected[1], 2e-3);
    EXPECT_NEAR(out.at(0, 0)[2], expected[2], 2e-3);
    EXPECT_EQ(out.at(1, 0)[1], 0.3f);  // the plate shows through, untouched

    r = comp::test::run_comp({"-e", "Logo over Plate", "Logo=logo.png", "Plate=plate.exr", "-o", "out.png"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    unsetenv("OCIO");
    const comp::Image png = comp::read(dir.file("out.png"));  // back in linear Rec.709
    EXPECT_EQ(png.at(0, 0)[0], orange[0]);  // the logo's own 8-bit codes
    EXPECT_EQ(png.at(0, 0)[1], orange[1]);
    const float shown[3] = {png.at(1, 0)[0], png.at(1, 0)[1], png.at(1, 0)[2]};
    rec709_to_acescg(shown, expected);  // the plate, to within an 8-bit code
    EXPECT_NEAR(expected[0], 0.18, 0.004);
    EXPECT_NEAR(expected[1], 0.3, 0.006);
    EXPECT_NEAR(expected[2], 0.5, 0.01);
}

}  // namespace

// OpenGL's per-fragment operations: each test and blend against its formula, then as scenes
// (scissor, the cut-out leaf's alpha test, the lecture's front-to-back demo, a stencilled
// mirror, depth functions).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/fragment_ops.h"  // private: the tests and the blend equation, checked against GL's formulas
#include "support/files.h"
#include "support/scenes.h"

using namespace comp::raster;
using comp::test::render_text;

TEST(FragmentOps, CompareFunctionsAreGls) {
    const CompareFunc all[] = {CompareFunc::Never, CompareFunc::Less, CompareFunc::Equal, CompareFunc::Lequal,
                               CompareFunc::Greater, CompareFunc::Notequal, CompareFunc::Gequal, CompareFunc::Always};
    // value < ref, value == ref, value > ref
    const bool want[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
    for (int f = 0; f < 8; ++f) {
        EXPECT_EQ(compare(all[f], 0.25f, 0.5f), want[f][0]) << f;
        EXPECT_EQ(compare(all[f], 0.5f, 0.5f), want[f][1]) << f;
        EXPECT_EQ(compare(all[f], 0.75f, 0.5f), want[f][2]) << f;
    }
}

TEST(FragmentOps, StencilOpsAndTheOrderOfTests) {
    FragmentState s;
    s.stencil_test = true;
    s.stencil = {CompareFunc::Equal, 1, 0xff, 0xff, StencilOp::Invert, StencilOp::Incr, StencilOp::Replace};
    float depth = 0.5f;
    std::uint8_t st = 0;
    // Stencil fails (1 != 0): the fail op, no depth change.
    EXPECT_FALSE(stencil_and_depth(s, 0.25f, depth, st));
    EXPECT_EQ(st, 0xff);
    EXPECT_EQ(depth, 0.5f);
    // Stencil passes, depth fails (0.75 < 0.5 is false): zfail (incr, clamped at 255).
    s.stencil.func = CompareFunc::Always;
    EXPECT_FALSE(stencil_and_depth(s, 0.75f, depth, st));
    EXPECT_EQ(st, 0xff);
    // Both pass: zpass (replace with ref 1) and the depth is written.
    EXPECT_TRUE(stencil_and_depth(s, 0.25f, depth, st));
    EXPECT_EQ(st, 1);
    EXPECT_EQ(depth, 0.25f);
    // The masks: the func compares ref & mask with stencil & mask; the write mask keeps bits.
    s.stencil = {CompareFunc::Equal, 0x13, 0x0f, 0xf0, StencilOp::Keep, StencilOp::Keep, StencilOp::Zero};
    st = 0x33;  // 0x13 & 0x0f == 0x33 & 0x0f
    s.depth_write = false;
    EXPECT_TRUE(stencil_and_depth(s, 0.1f, depth, st));
    EXPECT_EQ(st, 0x03);     // zero through write mask 0xf0
    EXPECT_EQ(depth, 0.25f);  // depth mask off
    // Wrapping and clamping.
    s.stencil = {CompareFunc::Always, 0, 0xff, 0xff, StencilOp::Keep, StencilOp::Keep, StencilOp::DecrWrap};
    st = 0;
    s.depth_test = false;
    EXPECT_TRUE(stencil_and_depth(s, 0.9f, depth, st));
    EXPECT_EQ(st, 0xff);
    EXPECT_EQ(depth, 0.25f);  // the depth test off writes no depth
    s.stencil.zpass = StencilOp::IncrWrap;
    EXPECT_TRUE(stencil_and_depth(s, 0.9f, depth, st));
    EXPECT_EQ(st, 0);
    s.stencil.zpass = StencilOp::Decr;
    EXPECT_TRUE(stencil_and_depth(s, 0.9f, depth, st));
    EXPECT_EQ(st, 0);
}

TEST(FragmentOps, BlendFactorsAndEquationsFollowTheFormula) {
    const comp::Pixel src{0.6f, 0.3f, 0.9f, 0.4f}, dst{0.2f, 0.5f, 0.1f, 0.7f};
    BlendState b;
    // glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA, ONE, ONE_MINUS_SRC_ALPHA) on a straight
    // source is premultiplied over.
    b.src_rgb = BlendFactor::SrcAlpha, b.dst_rgb = BlendFactor::OneMinusSrcAlpha;
    b.src_alpha = BlendFactor::One, b.dst_alpha = BlendFactor::OneMinusSrcAlpha;
    comp::Pixel r = blend(b, src, dst);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(r[c], src[c] * 0.4f + 0.6f * dst[c]);
    EXPECT_FLOAT_EQ(r[3], 0.4f + 0.6f * 0.7f);
    // Under, the front-to-back demo: (ONE_MINUS_DST_ALPHA, ONE).
    b = {};
    b.src_rgb = b.src_alpha = BlendFactor::OneMinusDstAlpha, b.dst_rgb = b.dst_alpha = BlendFactor::One;
    r = blend(b, src, dst);
    for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(r[c], 0.3f * src[c] + dst[c]);
    // Constant colour and alpha, and the subtracting equations.
    b = {};
    b.color = {0.5f, 0.25f, 0.125f, 0.75f};
    b.src_rgb = BlendFactor::ConstantColor, b.dst_rgb = BlendFactor::OneMinusConstantAlpha;
    b.src_alpha = BlendFactor::ConstantAlpha, b.dst_alpha = BlendFactor::DstColor;
    b.eq_rgb = BlendEquation::Subtract, b.eq_alpha = BlendEquation::ReverseSubtract;
    r = blend(b, src, dst);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(r[c], b.color[c] * src[c] - 0.25f * dst[c]);
    EXPECT_FLOAT_EQ(r[3], 0.7f * 0.7f - 0.75f * 0.4f);
    // Min and max ignore the factors.
    b.eq_rgb = BlendEquation::Min, b.eq_alpha = BlendEquation::Max;
    r = blend(b, src, dst);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(r[c], std::min(src[c], dst[c]));
    EXPECT_FLOAT_EQ(r[3], 0.7f);
    // The remaining factors.
    b = {};
    b.src_rgb = BlendFactor::SrcAlphaSaturate, b.dst_rgb = BlendFactor::OneMinusSrcColor;
    b.src_alpha = BlendFactor::SrcAlphaSaturate, b.dst_alpha = BlendFactor::OneMinusDstColor;
    r = blend(b, src, dst);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(r[c], std::min(0.4f, 0.3f) * src[c] + (1 - src[c]) * dst[c]);
    EXPECT_FLOAT_EQ(r[3], 0.4f + 0.3f * 0.7f);
    b.src_rgb = BlendFactor::DstAlpha, b.dst_rgb = BlendFactor::SrcColor;
    b.src_alpha = BlendFactor::Zero, b.dst_alpha = BlendFactor::OneMinusConstantColor;
    r = blend(b, src, dst);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(r[c], 0.7f * src[c] + src[c] * dst[c]);
    EXPECT_FLOAT_EQ(r[3], 0.7f);
}

namespace {

// An unlit quad from (x0, y0) to (x1, y1) at depth z in a 2D frame [0, 8]^2 of 8x8 pixels.
std::string rect(const std::string& name, float x0, float y0, float x1, float y1, float z, const std::string& extra) {
    return R"({"name": ")" + name + R"(", "type": "rect2d", "left": )" + std::to_string(x0) + R"(, "right": )" +
           std::to_string(x1) + R"(, "bottom": )" + std::to_string(y0) + R"(, "top": )" + std::to_string(y1) +
           R"(, "transform": [{"translate": [0, 0, )" + std::to_string(z) + "]}]" + extra + "}";
}

std::string frame(const std::string& objects) {
    return R"({"image": {"width": 8, "height": 8},
      "camera": {"ortho": {"left": 0, "right": 8, "bottom": 0, "top": 8, "near": -10, "far": 10}},
      "objects": [)" + objects + "]}";
}

}  // namespace

TEST(FragmentScenes, ScissorIsGlsWindowRectangle) {
    // glScissor(1, 2, 3, 1): columns 1..3 of the third row from the bottom, raster row 5.
    comp::Image img = render_text(frame(rect("A", 0, 0, 8, 8, 0, R"(, "color": [1, 0, 0], "scissor": [1, 2, 3, 1])")));
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            EXPECT_EQ(img.at(x, y)[3], (y == 5 && x >= 1 && x <= 3) ? 1.f : 0.f) << x << "," << y;
}

TEST(FragmentScenes, CutOutLeafByAlphaTest) {
    // A leaf texture whose alpha is 1 or 0 (a checker of leaf and hole), drawn with
    // glAlphaFunc(GL_GREATER, 0.5) and no blending in front of a blue wall: every pixel is
    // either the leaf, opaque, or the wall seen through a hole; nothing is half blended.
    std::string leaf = R"(, "color": [1, 1, 1], "blend": false, "alpha_func": "greater", "alpha_ref": 0.5,
        "texture": {"checker": {"checks": 4, "size": 8, "colors": [[0.1, 0.8, 0.2, 1], [0, 0, 0, 0]]},
                    "min_filter": "nearest", "mag_filter": "nearest", "mode": "replace"})";
    comp::Image img = render_text(frame(rect("Wall", 0, 0, 8, 8, -1, R"(, "color": [0, 0, 1])") + "," +
                                        rect("Leaf", 0, 0, 8, 8, 0, leaf)));
    int leaves = 0, holes = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            comp::Pixel p = img.at(x, y);
            if (p[1] == 0.8f && p[3] == 1.f) ++leaves;
            else if (p[2] == 1.f && p[3] == 1.f) ++holes;
        }
    EXPECT_EQ(leaves, 32);
    EXPECT_EQ(holes, 32);
    // Without the alpha test the holes replace the wall with transparent black.
    std::string no_test = leaf;
    no_test.replace(no_test.find(R"("alpha_func": "greater", )"), 25, "");
    comp::Image bare = render_text(frame(rect("Wall", 0, 0, 8, 8, -1, R"(, "color": [0, 0, 1])") + "," +
                                         rect("Leaf", 0, 0, 8, 8, 0, no_test)));
    EXPECT_EQ(bare.at(0, 0)[3] + bare.at(2, 0)[3], 1.f);
}

TEST(FragmentScenes, LectureFrontToBackEqualsBackToFront) {
    // The lecture's demo: premultiplied layers drawn nearest first with
    // glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE) give what back-to-front over gives.
    const char* under = R"(, "depth_test": false, "blend": {"src": "one_minus_dst_alpha", "dst": "one"})";
    auto layer = [&](const std::string& n, float x0, float z, const char* col, bool ftb) {
        return rect(n, x0, 1, x0 + 4, 7, z, std::string(R"(, "premultiplied": true, "color": )") + col + (ftb ? under : ""));
    };
    std::string a = layer("Near", 1, 2, "[0.5, 0, 0, 0.5]", true), b = layer("Mid", 2, 1, "[0, 0.3, 0, 0.4]", true),
                c = layer("Far", 3, 0, "[0, 0, 0.6, 0.75]", true);
    comp::Image ftb = render_text(frame(a + "," + b + "," + c));
    comp::Image btf = render_text(frame(layer("Far", 3, 0, "[0, 0, 0.6, 0.75]", false) + "," +
                                        layer("Mid", 2, 1, "[0, 0.3, 0, 0.4]", false) + "," +
                                        layer("Near", 1, 2, "[0.5, 0, 0, 0.5]", false)));
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            for (int ch = 0; ch < 4; ++ch) EXPECT_NEAR(ftb.at(x, y)[ch], btf.at(x, y)[ch], 1e-6) << x << "," << y;
    EXPECT_NEAR(ftb.at(3, 3)[3], 1 - 0.5 * 0.6 * 0.25, 1e-6);  // all three overlap there
}

TEST(FragmentScenes, StencilledMirrorShowsTheReflectionOnlyInsideIt) {
    // The classic mirror: the mirror writes 1 into the stencil (colour kept: blend ZERO, ONE),
    // then the reflected world is drawn only where the stencil is 1, then the mirror's glass.
    std::string mirror = rect("Mirror", 2, 2, 6, 6, 0, R"(, "color": [1, 1, 1], "depth_write": false,
        "stencil": {"func": "always", "ref": 1, "zpass": "replace"}, "blend": {"src": "zero", "dst": "one"})");
    std::string reflected = rect("Reflected", 0, 0, 8, 8, -1, R"(, "color": [1, 0.5, 0], "depth_test": false,
        "stencil": {"func": "equal", "ref": 1})");
    std::string glass = rect("Glass", 2, 2, 6, 6, 0.5f, R"(, "color": [0.5, 0.5, 1, 0.25], "depth_test": false)");
    comp::Image img = render_text(frame(mirror + "," + reflected + "," + glass));
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            bool inside = x >= 2 && x < 6 && y >= 2 && y < 6;
            if (!inside) {
                EXPECT_EQ(img.at(x, y)[3], 0.f) << x << "," << y;
                continue;
            }
            // Glass (premultiplied over): 0.25 * (0.5, 0.5, 1) + 0.75 * (1, 0.5, 0).
            EXPECT_NEAR(img.at(x, y)[0], 0.125 + 0.75, 1e-6);
            EXPECT_NEAR(img.at(x, y)[2], 0.25, 1e-6);
            EXPECT_NEAR(img.at(x, y)[3], 1.0, 1e-6);
        }
}

TEST(FragmentScenes, DepthFunctionAndWriteMask) {
    // Near square (z = 1, window depth smaller), then a far full quad with GL_GEQUAL: it
    // shows only where something nearer is, i.e. inside the square.
    std::string near = rect("Near", 2, 2, 6, 6, 1, R"(, "color": [1, 0, 0])");
    std::string far = rect("Far", 0, 0, 8, 8, -1, R"(, "color": [0, 1, 0], "depth_func": "gequal")");
    comp::Image img = render_text(frame(near + "," + far));
    EXPECT_EQ(img.at(3, 3)[1], 1.f);
    EXPECT_EQ(img.at(0, 0)[3], 0.f);
    // depth_write false on the near square: the far quad, GL_LESS, covers everything.
    std::string ghost = rect("Near", 2, 2, 6, 6, 1, R"(, "color": [1, 0, 0], "depth_write": false, "depth_func": "less")");
    comp::Image over = render_text(frame(ghost + "," + rect("Far", 0, 0, 8, 8, -1, R"(, "color": [0, 1, 0])")));
    EXPECT_EQ(over.at(3, 3)[1], 1.f);
    EXPECT_EQ(over.at(3, 3)[0], 0.f);
}

TEST(FragmentScenes, BadStateIsRefusedWithItsField) {
    auto message = [](const std::string& extra) {
        try {
            parse_scene(frame(rect("A", 0, 0, 8, 8, 0, extra)), "test.json");
        } catch (const comp::Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(R"(, "alpha_func": "greatr")").find("objects[0].alpha_func: unknown value 'greatr' (did you mean 'greater'?)"),
              std::string::npos);
    EXPECT_NE(message(R"(, "blend": {"src": "one", "dts": "zero"})").find("objects[0].blend.dts: unknown key"),
              std::string::npos);
    EXPECT_NE(message(R"(, "stencil": {"ref": 256})").find("objects[0].stencil.ref: 256 is out of range"), std::string::npos);
    EXPECT_NE(message(R"(, "scissor": [0, 0, -1, 2])").find("objects[0].scissor"), std::string::npos);
}

TEST(FragmentScenes, ExampleFrontToBackIsOverBackToFront) {
    // examples/scenes/front_to_back.json without its blend and depth keys is drawn the
    // ordinary way: sorted back to front with premultiplied over.
    std::string path = std::string(COMP_SOURCE_DIR) + "/examples/scenes/front_to_back.json";
    nlohmann::json j = nlohmann::json::parse(comp::test::slurp(path));
    for (auto& o : j["objects"]) o.erase("blend"), o.erase("depth_test");
    RenderRequest req;
    req.samples = 1;
    comp::Image ftb = render(*load_scene(path), req), btf = render(*parse_scene(j.dump(), "test.json"), req);
    ASSERT_EQ(ftb.data(), btf.data());
    double worst = 0;
    for (int y = ftb.data().y0; y < ftb.data().y1; ++y)
        for (int x = ftb.data().x0; x < ftb.data().x1; ++x)
            for (int c = 0; c < 4; ++c) worst = std::max(worst, double(std::abs(ftb.at(x, y)[c] - btf.at(x, y)[c])));
    EXPECT_LT(worst, 1e-6);
}

TEST(FragmentScenes, ExampleLeafIsOpaqueOrWallNeverHalfBlended) {
    RenderRequest req;
    req.samples = 1;
    comp::Image img = render(*load_scene(std::string(COMP_SOURCE_DIR) + "/examples/scenes/leaf.json"), req);
    int leaf = 0, wall = 0;
    for (int y = img.data().y0; y < img.data().y1; ++y)
        for (int x = img.data().x0; x < img.data().x1; ++x) {
            comp::Pixel p = img.at(x, y);
            EXPECT_TRUE(p[3] == 0.f || p[3] == 1.f) << x << "," << y;
            // green_plastic is green; the pearl wall is reddish.
            if (p[3] == 1.f) (p[1] > p[0] ? leaf : wall)++;
        }
    EXPECT_GT(leaf, 1000);
    EXPECT_GT(wall, 1000);
}

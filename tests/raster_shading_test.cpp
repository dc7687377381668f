// The rasterizer's pixels: the lighting formula by hand, fog, shadows (acne and bias, the
// shadow pass), transparency (sorted against order-independent) and the lecture's demos.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/math.h"  // private: the renderer's perspective, look_at and inverse, to find where a point lands
#include "raster/shade.h"  // private: the lighting formula, one fragment and eight lanes
#include "support/files.h"
#include "support/scenes.h"

using namespace comp::raster;
using comp::test::render_text;

namespace {

std::string read_example(const std::string& name) {
    return comp::test::slurp(std::string(COMP_SOURCE_DIR) + "/examples/scenes/" + name);
}

struct D3 {
    double x, y, z;
};
D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
double dot3(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
D3 unit(D3 a) {
    double l = std::sqrt(dot3(a, a));
    return {a.x / l, a.y / l, a.z / l};
}

// The pixel that a world point projects into.
std::pair<int, int> project(const Mat4& proj, const Mat4& view, Vec3 p, int w, int h) {
    Vec4 c = proj * (view * Vec4(p, 1.f));
    double x = (c.x / c.w + 1) / 2 * w, y = (1 - c.y / c.w) / 2 * h;
    return {int(std::floor(x)), int(std::floor(y))};
}

}  // namespace

TEST(RasterLighting, PhongPixelMatchesTheFixedFunctionFormulaByHand) {
    // A ruby quad filling the view at z = -5, lit by one point light with attenuation, seen
    // from the origin (view = identity, so world = eye coordinates).
    std::string json = R"({"image": {"width": 64, "height": 64},
      "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "ambient": [0.2, 0.2, 0.2],
      "lights": [{"type": "point", "position": [2, 3, 0], "ambient": [0.1, 0.1, 0.1],
                  "diffuse": [1, 1, 1], "specular": [1, 1, 1], "attenuation": [1, 0.1, 0.01]}],
      "objects": [{"type": "quad", "material": "ruby", "shading": "phong",
                   "transform": [{"translate": [-10, -10, -5]}, {"scale": 20}]}]})";
    comp::Image img = render_text(json);
    // ruby: ka (.1745 .01175 .01175), kd (.61424 .04136 .04136), ks (.727811 .626959 .626959), n = 76.8
    const double ka[3] = {0.1745, 0.01175, 0.01175}, kd[3] = {0.61424, 0.04136, 0.04136};
    const double ks[3] = {0.727811, 0.626959, 0.626959}, shin = 76.8;
    for (auto [px, py] : {std::pair{40, 20}, std::pair{10, 50}, std::pair{33, 31}}) {
        // The pixel centre's ray (fovy 90: tan 45 = 1) meets the plane z = -5 at p.
        D3 d{(px + 0.5) / 64 * 2 - 1, 1 - (py + 0.5) / 64 * 2, -1};
        D3 p{d.x * 5, d.y * 5, -5};
        D3 n{0, 0, 1};
        D3 tl = D3{2, 3, 0} - p;
        double dist = std::sqrt(dot3(tl, tl));
        D3 L = unit(tl), v = unit(D3{-p.x, -p.y, -p.z});
        D3 hv = unit(L + v);
        double att = 1 / (1 + 0.1 * dist + 0.01 * dist * dist);
        double ndotl = std::max(dot3(n, L), 0.0), ndoth = std::max(dot3(n, hv), 0.0);
        for (int c = 0; c < 3; ++c) {
            double expect = ka[c] * 0.2 + att * (ka[c] * 0.1 + ndotl * kd[c] * 1 + std::pow(ndoth, shin) * ks[c] * 1);
            EXPECT_NEAR(img.at(px, py)[c], expect, 2e-5) << "pixel " << px << "," << py << " channel " << c;
        }
        EXPECT_FLOAT_EQ(img.at(px, py)[3], 1.f);
    }
}

TEST(RasterLighting, OutsideASpotConeOnlyGlobalAmbientAndEmissionRemain) {
    std::string json = R"({"image": {"width": 16, "height": 16},
      "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "ambient": [0.2, 0.3, 0.4],
      "lights": [{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, 1], "cutoff": 30,
                  "ambient": [1, 1, 1]}],
      "objects": [{"type": "quad", "material": {"ambient": [0.5, 0.5, 0.5], "emissive": [0.01, 0.02, 0.03]},
                   "transform": [{"translate": [-10, -10, -5]}, {"scale": 20}]}]})";
    comp::Image img = render_text(json);
    // The spot shines along +z, away from the quad: spot = 0 kills even its ambient term.
    EXPECT_NEAR(img.at(8, 8)[0], 0.01 + 0.5 * 0.2, 1e-6);
    EXPECT_NEAR(img.at(8, 8)[1], 0.02 + 0.5 * 0.3, 1e-6);
    EXPECT_NEAR(img.at(8, 8)[2], 0.03 + 0.5 * 0.4, 1e-6);
}

TEST(RasterLighting, LinearFogByEyeDistance) {
    std::string json = R"({"image": {"width": 16, "height": 16},
      "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "fog": {"mode": "linear", "start": 0, "end": 10, "color": [0, 0, 1]},
      "objects": [{"type": "quad", "lit": false, "color": [1, 1, 1, 1],
                   "transform": [{"translate": [-10, -10, -5]}, {"scale": 20}]}]})";
    comp::Image img = render_text(json);
    for (auto [px, py] : {std::pair{8, 8}, std::pair{1, 14}}) {
        D3 p{((px + 0.5) / 16 * 2 - 1) * 5, (1 - (py + 0.5) / 16 * 2) * 5, -5};
        double f = (10 - std::sqrt(dot3(p, p))) / 10;
        EXPECT_NEAR(img.at(px, py)[0], f, 1e-5);
        EXPECT_NEAR(img.at(px, py)[2], f + (1 - f), 1e-5);
    }
}

namespace {
// A floor (y = 0, 20 x 20) seen from above and in front, a directional light from the side.
std::string floor_scene(const std::string& bias, const std::string& extra_objects, Vec3 light_dir) {
    std::ostringstream s;
    s << R"({"image": {"width": 96, "height": 96},
      "camera": {"perspective": {"fovy": 50, "near": 1, "far": 40}, "lookat": {"eye": [0, 5, 8], "at": [0, 0, 0]}},
      "lights": [{"name": "Sun", "type": "directional", "direction": [)"
      << light_dir.x << "," << light_dir.y << "," << light_dir.z << R"(], "ambient": [0.3, 0.3, 0.3],
                  "shadow": {"size": 256, "bias": )" << bias << R"(}}],
      "objects": [{"name": "Floor", "type": "quad", "material": "white_rubber",
                   "transform": [{"translate": [-10, 0, 10]}, {"rotate": [-90, 1, 0, 0]}, {"scale": 20}]})"
      << extra_objects << "]}";
    return s.str();
}
}  // namespace

TEST(RasterShadow, AcneWithoutBiasGoneWithSlopeBias) {
    // Only the floor: nothing can shadow it, so every shadowed pixel is self-shadowing acne.
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.samples = 1;
    Vec3 dir{1, 1.2f, 0.3f};
    comp::Image acne = render_text(floor_scene("[0, 0]", "", dir), req);
    comp::Image clean = render_text(floor_scene("[2, 4]", "", dir), req);
    int covered = 0, acned = 0;
    float worst = 0;
    for (int y = acne.data().y0; y < acne.data().y1; ++y)
        for (int x = acne.data().x0; x < acne.data().x1; ++x) {
            acned += acne.at(x, y)[3] > 0.5f;
            ++covered;
            worst = std::max(worst, clean.at(x, y)[3]);
        }
    EXPECT_GT(acned, covered / 10) << "expected self-shadowing without bias";
    EXPECT_EQ(worst, 0.f) << "bias (2, 4) should remove all acne";
}

TEST(RasterShadow, ShadowPassAndColourPassUnderACube) {
    // The light straight down: the cube at height 1 shadows the floor square under it.
    std::string cube = R"(, {"name": "Cube", "type": "cube", "material": "gold", "transform": [{"translate": [0, 1, 0]}]})";
    std::string json = floor_scene("[2, 4]", cube, {0, 1, 0});
    auto scene = parse_scene(json, "test.json");
    Mat4 proj = perspective(50, 1, 1, 40), view = look_at({0, 5, 8}, {0, 0, 0}, {0, 1, 0});
    auto [sx, sy] = project(proj, view, {0, 0, 0.3f}, 96, 96);   // under the cube, seen past its front
    auto [lx, ly] = project(proj, view, {2.5f, 0, 0}, 96, 96);   // open floor
    RenderRequest req;
    req.samples = 1;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    comp::Image sh = render(*scene, req);
    EXPECT_FLOAT_EQ(sh.at(sx, sy)[0], 0.f);
    EXPECT_FLOAT_EQ(sh.at(lx, ly)[3], 0.f);
    // Under the cube all direct light is lost: alpha = Y(D) / Y(A + D), A = ka (.2 + .3) = .025
    // and D = kd + ks (n.h)^10 for white_rubber (grey, so Y of a grey is its value).
    {
        Mat4 inv = inverse(proj * view);
        Vec4 q0 = inv * Vec4(float((sx + 0.5) / 96 * 2 - 1), float(1 - (sy + 0.5) / 96 * 2), -1.f, 1.f);
        Vec4 q1 = inv * Vec4(float((sx + 0.5) / 96 * 2 - 1), float(1 - (sy + 0.5) / 96 * 2), 1.f, 1.f);
        D3 a{q0.x / q0.w, q0.y / q0.w, q0.z / q0.w}, b{q1.x / q1.w, q1.y / q1.w, q1.z / q1.w};
        double t = a.y / (a.y - b.y);
        D3 p{a.x + t * (b.x - a.x), 0, a.z + t * (b.z - a.z)};
        D3 hv = unit(D3{0, 1, 0} + unit(D3{0, 5, 8} - p));
        double d = 0.5 + 0.7 * std::pow(hv.y, 10);
        EXPECT_NEAR(sh.at(sx, sy)[3], d / (0.025 + d), 1e-5);
    }

    // The colour pass: in shadow only ambient remains, ka * (global .2 + light .3);
    // in the light the full formula (n = +y, L = +y, white_rubber).
    req.pass = Pass::Color;
    comp::Image col = render(*scene, req);
    EXPECT_NEAR(col.at(sx, sy)[0], 0.05 * 0.2 + 0.05 * 0.3, 1e-6);
    // The lit pixel: recompute its floor point from the pixel centre's ray.
    Mat4 inv = inverse(proj * view);
    auto unproject = [&](double ndc_z) {
        Vec4 q = inv * Vec4(float((lx + 0.5) / 96 * 2 - 1), float(1 - (ly + 0.5) / 96 * 2), float(ndc_z), 1.f);
        return D3{q.x / q.w, q.y / q.w, q.z / q.w};
    };
    D3 a = unproject(-1), b = unproject(1);
    double t = a.y / (a.y - b.y);
    D3 p{a.x + t * (b.x - a.x), 0, a.z + t * (b.z - a.z)};
    D3 v = unit(D3{0, 5, 8} - p), hv = unit(D3{0, 1, 0} + v);
    double spec = std::pow(std::max(hv.y, 0.0), 10);
    // white_rubber: ka .05, kd .5, ks .7.
    double expect = 0.05 * 0.2 + 0.05 * 0.3 + 0.5 * 1 + spec * 0.7;
    EXPECT_NEAR(col.at(lx, ly)[0], expect, 2e-4);
}

TEST(RasterShadow, NonReceiversIgnoreShadows) {
    // No receiver among the chosen objects: the colour pass must equal one without shadows.
    std::string cube = R"(, {"name": "Cube", "type": "cube", "material": "gold", "receive_shadows": false,
        "transform": [{"translate": [0, 1, 0]}]})";
    RenderRequest req;
    req.objects = {"Cube"};
    req.samples = 1;
    comp::Image with = render_text(floor_scene("[2, 4]", cube, {0.3f, 1, 0.2f}), req);
    std::string no_shadow = floor_scene("[2, 4]", cube, {0.3f, 1, 0.2f});
    no_shadow.replace(no_shadow.find(R"("shadow": {"size": 256, "bias": [2, 4]})"),
                      std::string(R"("shadow": {"size": 256, "bias": [2, 4]})").size(), R"("shadow": false)");
    comp::Image without = render_text(no_shadow, req);
    ASSERT_EQ(with.data(), without.data());
    for (int y = with.data().y0; y < with.data().y1; ++y)
        for (int x = with.data().x0; x < with.data().x1; ++x) ASSERT_EQ(with.at(x, y)[0], without.at(x, y)[0]);
}

TEST(RasterTransparency, SortedAndOrderIndependentAgreeOnTheLectureScene) {
    std::string sorted = read_example("transparent.json");
    ASSERT_FALSE(sorted.empty());
    std::string oit = sorted;
    oit.replace(oit.find("\"sorted\""), 8, "\"order_independent\"");
    RenderRequest req;
    req.samples = 1;
    comp::Image a = render_text(sorted, req), b = render_text(oit, req);
    ASSERT_EQ(a.data(), b.data());
    float worst = 0;
    int translucent = 0;
    for (int y = a.data().y0; y < a.data().y1; ++y)
        for (int x = a.data().x0; x < a.data().x1; ++x) {
            for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(a.at(x, y)[c] - b.at(x, y)[c]));
            translucent += a.at(x, y)[0] != b.at(x, y)[0] || a.at(x, y)[3] < 1;
        }
    EXPECT_LE(worst, 1e-6f);
}

TEST(RasterTransparency, OrderIndependentIsExactForIntersectingObjects) {
    // Red quad A in the plane z = -5; blue quad B through its centre turned 45 degrees about y,
    // so B is in front of A on the left and behind it on the right. Both alpha 1/2.
    auto scene = [](const char* mode) {
        return std::string(R"({"image": {"width": 64, "height": 64}, "transparency": ")") + mode + R"(",
          "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
          "objects": [
            {"name": "A", "type": "quad", "lit": false, "color": [1, 0, 0, 0.5],
             "transform": [{"translate": [-2, -2, -5]}, {"scale": 4}]},
            {"name": "B", "type": "quad", "lit": false, "color": [0, 0, 1, 0.5],
             "transform": [{"translate": [0, 0, -5]}, {"rotate": [45, 0, 1, 0]}, {"translate": [-2, -2, 0]}, {"scale": 4}]}]})";
    };
    RenderRequest req;
    req.samples = 1;
    comp::Image oit = render_text(scene("order_independent"), req);
    // Right of centre (x = +1 at z = -5 is column 38) A is nearer: A over B.
    comp::Pixel right = oit.at(38, 32), left = oit.at(25, 32);
    EXPECT_NEAR(right[0], 0.5, 1e-6);   // (.5, 0, 0, .5) + .5 * (0, 0, .5, .5)
    EXPECT_NEAR(right[2], 0.25, 1e-6);
    EXPECT_NEAR(right[3], 0.75, 1e-6);
    EXPECT_NEAR(left[0], 0.25, 1e-6);   // B over A
    EXPECT_NEAR(left[2], 0.5, 1e-6);
    EXPECT_NEAR(left[3], 0.75, 1e-6);
    // Sorting whole objects cannot be right on both sides: their centres tie, so B (later)
    // is drawn over A everywhere.
    comp::Image sorted = render_text(scene("sorted"), req);
    EXPECT_NEAR(sorted.at(38, 32)[0], 0.25, 1e-6);
    EXPECT_NEAR(sorted.at(25, 32)[0], 0.25, 1e-6);
}

TEST(RasterTransparency, ClosedTransparentCubeShowsFarFacesThroughNearOnes) {
    // An unlit cube, alpha 1/2, seen face on: a pixel in its middle sees the far face through
    // the near one, so alpha is 1 - (1/2)^2 = 3/4 in both modes.
    for (const char* mode : {"sorted", "order_independent"}) {
        std::string json = std::string(R"({"image": {"width": 32, "height": 32}, "transparency": ")") + mode + R"(",
          "camera": {"perspective": {"fovy": 60, "near": 0.1, "far": 100}},
          "objects": [{"type": "cube", "lit": false, "color": [0.2, 0.4, 0.8, 0.5], "transform": [{"translate": [0, 0, -3]}]}]})";
        comp::Image img = render_text(json);
        EXPECT_NEAR(img.at(16, 16)[3], 0.75, 1e-6) << mode;
        EXPECT_NEAR(img.at(16, 16)[2], 0.8 * 0.75, 1e-6) << mode;
    }
}

TEST(RasterDemo, LectureBlendingColours) {
    auto scene = load_scene(std::string(COMP_SOURCE_DIR) + "/examples/scenes/blending.json");
    RenderRequest req;
    req.samples = 1;
    comp::Image img = render(*scene, req);
    EXPECT_EQ(img.display(), (comp::Box{0, 0, 512, 512}));
    // The grey square spans world -4.5..4.5: pixels 25.6..486.4.
    EXPECT_EQ(img.data(), (comp::Box{25, 25, 487, 487}));
    auto pixel = [](double x, double y) { return std::pair{int((x + 5) / 10 * 512), int((5 - y) / 10 * 512)}; };
    // Straight colours composited back to front: D = a*C + (1-a)*D, the (SRC_ALPHA,
    // ONE_MINUS_SRC_ALPHA) demo, equal to premultiplied over.
    struct C {
        double r, g, b, a;
    };
    auto over = [](C d, C s) { return C{s.a * s.r + (1 - s.a) * d.r, s.a * s.g + (1 - s.a) * d.g, s.a * s.b + (1 - s.a) * d.b,
                                        s.a + (1 - s.a) * d.a}; };
    C grey{0.15, 0.15, 0.15, 1}, green{0.561, 0.737, 0.561, 1}, blue{0.259, 0.259, 0.435, 0.8},
        red{1.0, 0.2, 0.0, 0.55}, yellow{1.0, 1.0, 0.2, 0.3};
    auto expect_at = [&](double x, double y, C e) {
        auto [px, py] = pixel(x, y);
        comp::Pixel p = img.at(px, py);
        EXPECT_NEAR(p[0], e.r, 1e-6) << x << "," << y;
        EXPECT_NEAR(p[1], e.g, 1e-6) << x << "," << y;
        EXPECT_NEAR(p[2], e.b, 1e-6) << x << "," << y;
        EXPECT_NEAR(p[3], e.a, 1e-6) << x << "," << y;
    };
    expect_at(1, 1, over(over(over(grey, blue), red), yellow));  // (.759718, .451718, .17907, 1)
    expect_at(-3.8, -3.8, over(grey, blue));
    expect_at(-3.2, -3.2, over(over(grey, blue), red));
    expect_at(3.2, 3.2, over(grey, yellow));
    expect_at(4.2, -4.2, grey);
    expect_at(0, 4, green);
    expect_at(0, 1, over(over(over(green, blue), red), yellow));
    expect_at(4.8, 4.8, C{0, 0, 0, 0});
    // The vertical line is 5 pixels wide around x = 256: [253.5, 258.5) holds the centres of
    // columns 253..257 (its left edge is a left edge, so 253.5 itself is in).
    int row = pixel(0, 4).second;
    for (int x = 251; x <= 259; ++x) {
        bool in = x >= 253 && x <= 257;
        EXPECT_NEAR(img.at(x, row)[1], in ? green.g : grey.g, 1e-6) << "column " << x;
    }
}

TEST(RasterDemo, ExampleScenesRenderTheirNamedLayers) {
    for (const char* name : {"blending.json", "transparent.json", "shadow.json", "planet.json"}) {
        auto scene = load_scene(std::string(COMP_SOURCE_DIR) + "/examples/scenes/" + name);
        for (const auto& o : object_names(*scene)) {
            RenderRequest req;
            req.objects = {o};
            req.samples = 1;
            comp::Image img = render(*scene, req);
            EXPECT_FALSE(img.data().empty()) << name << " " << o;
        }
    }
    // shadow.json: the box's shadow on the floor as a matte.
    auto scene = load_scene(std::string(COMP_SOURCE_DIR) + "/examples/scenes/shadow.json");
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    req.samples = 1;
    comp::Image sh = render(*scene, req);
    int dark = 0;
    for (int y = sh.data().y0; y < sh.data().y1; ++y)
        for (int x = sh.data().x0; x < sh.data().x1; ++x) dark += sh.at(x, y)[3] > 0.9f;
    EXPECT_GT(dark, 500);
}

TEST(RasterPasses, MatteAndDepth) {
    std::string json = R"({"image": {"width": 32, "height": 32},
      "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "objects": [{"name": "Q", "type": "quad", "lit": false, "color": [1, 0, 0, 0.4],
                   "transform": [{"translate": [-10, -10, -5]}, {"scale": 20}]}]})";
    RenderRequest req;
    req.pass = Pass::Matte;
    comp::Image m = render_text(json, req);
    EXPECT_NEAR(m.at(16, 16)[0], 0.4, 1e-6);
    EXPECT_NEAR(m.at(16, 16)[3], 0.4, 1e-6);
    req.pass = Pass::Depth;
    comp::Image d = render_text(json, req);
    ASSERT_TRUE(d.has_depth());
    EXPECT_NEAR(d.depth_at(16, 16), 5.0, 1e-4);  // eye distance along the view axis
    EXPECT_FLOAT_EQ(d.at(16, 16)[3], 1.f);
}

TEST(RasterRender, ThreadCountDoesNotChangeTheResult) {
    auto scene = load_scene(std::string(COMP_SOURCE_DIR) + "/examples/scenes/shadow.json");
    RenderRequest one, many;
    one.threads = 1;
    many.threads = 4;
    comp::Image a = render(*scene, one), b = render(*scene, many);
    ASSERT_EQ(a.data(), b.data());
    for (int y = a.data().y0; y < a.data().y1; ++y)
        for (int x = a.data().x0; x < a.data().x1; ++x)
            for (int c = 0; c < 4; ++c) ASSERT_EQ(a.at(x, y)[c], b.at(x, y)[c]);
}

TEST(RasterRender, ExplicitViewMatrixEqualsLookAt) {
    Mat4 v = look_at({1, 2, 5}, {0, 0, 0}, {0, 1, 0});
    std::ostringstream rows;
    for (int i = 0; i < 16; ++i) rows << (i ? "," : "") << v.m[i / 4][i % 4];
    auto scene = [](const std::string& place) {
        return R"({"image": {"width": 32, "height": 32}, "camera": {"perspective": {"fovy": 50}, )" + place + R"(},
          "lights": [{"type": "directional", "direction": [1, 1, 1]}],
          "objects": [{"type": "cube", "material": "brass"}]})";
    };
    comp::Image a = render_text(scene(R"("lookat": {"eye": [1, 2, 5], "at": [0, 0, 0]})"));
    comp::Image b = render_text(scene(R"("view": [)" + rows.str() + "]"));
    ASSERT_EQ(a.data(), b.data());
    for (int y = a.data().y0; y < a.data().y1; ++y)
        for (int x = a.data().x0; x < a.data().x1; ++x) EXPECT_NEAR(a.at(x, y)[0], b.at(x, y)[0], 1e-5);
}

TEST(RasterShadow, ShadowOverUnshadowedPlateIsTheShadowedPicture) {
    // Grey floor, white light: plate * (1 - alpha) equals the colour pass with shadows, per
    // channel, at every pixel (one sample, so no averaging of products).
    std::string cube = R"(, {"name": "Cube", "type": "cube", "material": "gold", "transform": [{"translate": [0.5, 1, 0]}]})";
    std::string with_shadow = floor_scene("[2, 4]", cube, {0.4f, 1, 0.3f});
    std::string no_shadow = with_shadow;
    no_shadow.replace(no_shadow.find(R"("shadow": {"size": 256, "bias": [2, 4]})"),
                      std::string(R"("shadow": {"size": 256, "bias": [2, 4]})").size(), R"("shadow": false)");
    RenderRequest req;
    req.samples = 1;
    req.objects = {"Floor"};
    comp::Image shadowed = render_text(with_shadow, req), plate = render_text(no_shadow, req);
    req.pass = Pass::Shadow;
    comp::Image matte = render_text(with_shadow, req);
    int dark = 0;
    for (int y = plate.data().y0; y < plate.data().y1; ++y)
        for (int x = plate.data().x0; x < plate.data().x1; ++x) {
            float a = matte.at(x, y)[3];
            dark += a > 0.5f;
            for (int c = 0; c < 3; ++c) {
                // black over plate: 0 + (1 - a) * plate
                EXPECT_NEAR((1 - a) * plate.at(x, y)[c], shadowed.at(x, y)[c], 2e-6) << x << "," << y;
            }
        }
    EXPECT_GT(dark, 50);  // the cube's shadow is there (about 100 pixels)
}

// The lighting formula for eight fragments at once (light_lanes<F8>, which the colour pass
// batches use) gives each lane the bits light_fragment() gives it alone: directional, point
// and spot lights (integer and fractional exponents), shiny and matte materials.
TEST(RasterLighting, EightLanesAreLightFragmentLaneByLane) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    Scene s;
    Light sun, bulb, spot, spot2;
    sun.type = LightType::Directional, sun.direction_eye = normalize(Vec3{0.3f, 1.f, 0.4f});
    bulb.type = LightType::Point, bulb.position_eye = {1, 2, -3}, bulb.k1 = 0.2f, bulb.k2 = 0.05f;
    spot.type = LightType::Spot, spot.position_eye = {0, 3, -2}, spot.direction_eye = normalize(Vec3{0, -1, -0.2f});
    spot.exponent = 12, spot.cos_cutoff = std::cos(0.6f);
    spot2 = spot, spot2.exponent = 2.5f, spot2.specular = {0, 0, 0};
    for (Light* l : {&sun, &bulb, &spot, &spot2}) s.lights.push_back(*l);
    for (float shininess : {16.f, 76.8f, 0.f}) {
        Material m;
        m.specular = {0.5f, 0.4f, 0.3f}, m.shininess = shininess, m.emissive = {0.01f, 0.02f, 0.03f};
        const LitTerms terms = lit_terms(s, m);
        for (int round = 0; round < 200; ++round) {
            Vec3 p[8], n[8];
            V3<F8> pl, nl;
            for (int j = 0; j < 8; ++j) {
                p[j] = {4 * u(rng), 4 * u(rng), -5 + 4 * u(rng)}, n[j] = normalize(Vec3{u(rng), u(rng), u(rng)});
                pl.x[j] = p[j].x, pl.y[j] = p[j].y, pl.z[j] = p[j].z, nl.x[j] = n[j].x, nl.y[j] = n[j].y, nl.z[j] = n[j].z;
            }
            LightingLanes<F8> l;
            light_lanes<F8>(s, terms, pl, nl, l);
            for (int j = 0; j < 8; ++j) {
                Lighting e = light_fragment(s, terms, p[j], n[j]);
                auto same = [](float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); };
                ASSERT_TRUE(same(l.ambient.x[j], e.ambient.x) && same(l.ambient.z[j], e.ambient.z)) << round;
                for (std::size_t i = 0; i < s.lights.size(); ++i)
                    ASSERT_TRUE(same(l.direct[i].x[j], e.direct[i].x) && same(l.direct[i].y[j], e.direct[i].y) &&
                                same(l.direct[i].z[j], e.direct[i].z))
                        << "light " << i << " lane " << j << " shininess " << shininess;
            }
        }
    }
}

// Specular and spot powers (lanes.h: integer exponents by repeated squaring, others as
// 2^(y log2 x), in double, rounded once) are within one ulp of std::pow, one fragment and
// eight alike; exactly 1 for the exponent 0 and at x = 1, 0 at x = 0.
TEST(RasterLighting, PowersAreWithinAnUlpOfPow) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.f, 1.f), frac(0.01f, 128.f);
    for (int i = 0; i < 20000; ++i) {
        const float y = i % 4 == 0 ? float(i % 129) : (i % 4 == 1 ? 76.8f : frac(rng));
        const float x = i % 7 ? u(rng) : 2 * u(rng);
        const float got = lane_pow(x, y), want = std::pow(x, y);
        ASSERT_TRUE(got == want || std::abs(got - want) <= std::nextafter(want, INFINITY) - want) << x << "^" << y;
        EXPECT_EQ(std::bit_cast<std::uint32_t>(lane_pow(splat(x), y)[i % 8]), std::bit_cast<std::uint32_t>(got));
    }
    for (float y : {0.f, 2.5f, 76.8f}) EXPECT_EQ(lane_pow(1.f, y), 1.f);
    EXPECT_EQ(lane_pow(0.f, 0.f), 1.f);
    EXPECT_EQ(lane_pow(0.f, 2.5f), 0.f);
    EXPECT_EQ(lane_pow(0.5f, 3.f), 0.125f);
    EXPECT_EQ(lane_pow(0.25f, 0.5f), 0.5f);
}

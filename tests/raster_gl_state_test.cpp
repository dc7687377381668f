// The rasterizer where it follows more of OpenGL's state: colour clamping, a point light's
// shadow view from the scene, GL_LINEAR depth-compare filtering, the coverage shadow matte.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/math.h"
#include "raster/scene.h"
#include "raster/shadow.h"  // private: the light's map and its filtering, checked against the formulas
#include "support/files.h"
#include "support/scenes.h"

using namespace comp::raster;
using comp::test::render_text;

namespace {

// One emissive quad filling a 4x4 frame: its colour is exactly the emission.
std::string emissive_quad(const std::string& extra) {
    return R"({"image": {"width": 4, "height": 4}, "camera": {"ortho": {"left": 0, "right": 1, "bottom": 0, "top": 1}},
      "ambient": [0, 0, 0)" "]" + extra + R"(,
      "objects": [{"name": "Q", "type": "quad", "alpha": 0.5,
                   "material": {"ambient": [0, 0, 0], "diffuse": [0, 0, 0], "emissive": [2, 0.5, -0.25]}}]})";
}

// A floor under a cube, a light straight down (as raster_shading_test's floor scene).
std::string floor_and_cube(const std::string& light, const std::string& top = "") {
    return R"({"image": {"width": 96, "height": 96})" + top + R"(,
      "camera": {"perspective": {"fovy": 50, "near": 1, "far": 40}, "lookat": {"eye": [0, 5, 8], "at": [0, 0, 0]}},
      "lights": [)" + light + R"(],
      "objects": [{"name": "Floor", "type": "quad", "material": "white_rubber",
                   "transform": [{"translate": [-10, 0, 10]}, {"rotate": [-90, 1, 0, 0]}, {"scale": 20}]},
                  {"name": "Cube", "type": "cube", "material": "gold", "transform": [{"translate": [0, 1, 0]}]}]})";
}

const char* sun = R"({"name": "Sun", "type": "directional", "direction": [0, 1, 0], "ambient": [0.3, 0.3, 0.3],
                      "shadow": {"size": 256, "bias": [2, 4]}})";

ShadowMap hand_map(int size, std::initializer_list<float> depth) {
    ShadowMap m;
    m.size = size;
    m.depth.reset(static_cast<float*>(std::malloc(sizeof(float) * std::size_t(size) * size)));
    int i = 0;
    for (float d : depth) m.depth[std::size_t(i++)] = d;
    return m;
}

}  // namespace

TEST(RasterClamp, SceneLinearByDefaultClampedAsGlWhenAsked) {
    comp::Image linear = render_text(emissive_quad(""));
    comp::Image clamped = render_text(emissive_quad(R"(, "clamp_color": true)"));
    // Premultiplied by alpha 0.5: unclamped (2, .5, -.25) * .5, clamped (1, .5, 0) * .5.
    EXPECT_FLOAT_EQ(linear.at(1, 1)[0], 1.0f);
    EXPECT_FLOAT_EQ(linear.at(1, 1)[2], -0.125f);
    EXPECT_FLOAT_EQ(clamped.at(1, 1)[0], 0.5f);
    EXPECT_FLOAT_EQ(clamped.at(1, 1)[1], 0.25f);
    EXPECT_FLOAT_EQ(clamped.at(1, 1)[2], 0.0f);
    EXPECT_FLOAT_EQ(clamped.at(1, 1)[3], 0.5f);
    // The object's own key overrides the scene's.
    std::string json = emissive_quad(R"(, "clamp_color": true)");
    json.insert(json.find(R"("alpha")"), R"("clamp_color": false, )");
    EXPECT_FLOAT_EQ(render_text(json).at(1, 1)[0], 1.0f);
}

TEST(RasterClamp, LectureCubeClampedStaysWithinOne) {
    // The ruby highlight of the transparent demo exceeds 1 in comp's scene-linear default.
    auto render_with = [](const std::string& clamp) {
        std::string j = R"({"image": {"width": 64, "height": 64},
          "camera": {"perspective": {"fovy": 30}, "lookat": {"eye": [0, 0, 6], "at": [0, 0, 0]}},
          "lights": [{"type": "directional", "direction": [0, 0, 1], "ambient": [0.5, 0.5, 0.5]}],
          "objects": [{"type": "sphere", "material": "ruby", "clamp_color": )" + clamp + "}]}";
        return render_text(j);
    };
    comp::Image a = render_with("false"), b = render_with("true");
    float brightest = 0, brightest_clamped = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            brightest = std::max(brightest, a.at(x, y)[0]);
            brightest_clamped = std::max(brightest_clamped, b.at(x, y)[0]);
        }
    EXPECT_GT(brightest, 1.05f);
    EXPECT_FLOAT_EQ(brightest_clamped, 1.0f);
}

TEST(RasterShadowView, PointLightMapLooksWhereTheSceneSays) {
    // A point light inside the scene would get a cube map; with `at` it gets one map, the
    // gluPerspective(fov) * gluLookAt(position, at, up) of a GL program.
    auto scene = parse_scene(floor_and_cube(R"({"name": "Bulb", "type": "point", "position": [0.5, 2, 0.2],
        "shadow": {"size": 64, "at": [0, 0, 0], "up": [0, 0, -1], "fov": 100, "near": 0.1, "far": 10}})"),
                             "test.json");
    const Light& l = scene->lights[0];
    EXPECT_EQ(shadow_map_faces(*scene, l), 1);
    tbb::task_arena arena(1);
    LightShadow ls = build_light_shadow(*scene, l, arena);
    ASSERT_EQ(ls.faces.size(), 1u);
    Mat4 want = perspective(100, 1, 0.1f, 10) * look_at({0.5f, 2, 0.2f}, {0, 0, 0}, {0, 0, -1}) * inverse(scene->camera.view);
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) EXPECT_NEAR(ls.faces[0].eye_to_clip.m[i][j], want.m[i][j], 1e-5) << i << "," << j;
}

TEST(RasterShadowView, BadViewsAreRefusedWithTheirField) {
    auto message = [](const std::string& light) {
        try {
            parse_scene(floor_and_cube(light), "test.json");
        } catch (const comp::Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(R"({"type": "spot", "position": [0, 5, 0], "direction": [0, -1, 0], "shadow": {"at": [0, 0, 0]}})")
                  .find("lights[0].shadow.at"),
              std::string::npos);
    EXPECT_NE(message(R"({"type": "point", "position": [0, 5, 0], "shadow": {"at": [0, 0, 0], "up": [0, 1, 0]}})")
                  .find("lights[0].shadow.up: up is parallel"),
              std::string::npos);
    EXPECT_NE(message(R"({"type": "point", "position": [0, 5, 0], "shadow": {"filter": "bilinear"}})")
                  .find("lights[0].shadow.filter: unknown value 'bilinear'"),
              std::string::npos);
}

TEST(RasterShadowFilter, LinearIsTheBilinearWeightOfFourComparisons) {
    // 2x2 map: depths .2 .9 / .9 .2 (rows top first); z = .5 is shadowed where depth is .2.
    ShadowMap m = hand_map(2, {0.2f, 0.9f, 0.9f, 0.2f});
    m.linear = true;
    // At (tx, ty) = (1.25, 0.75) the texel centres are 0.5 and 1.5: a = .75, b = .25.
    float a = 0.75f, b = 0.25f;
    float lit00 = 0, lit10 = 1, lit01 = 1, lit11 = 0;
    float want = (1 - b) * ((1 - a) * lit00 + a * lit10) + b * ((1 - a) * lit01 + a * lit11);
    EXPECT_FLOAT_EQ(m.filtered(1.25f, 0.75f, 0.5f), want);
    // Nearest: the one texel (1, 0), lit.
    m.linear = false;
    EXPECT_FLOAT_EQ(m.filtered(1.25f, 0.75f, 0.5f), 1.f);
    // Off the map counts as lit, with weights: at (0.25, 0.25) three of the four are off.
    m.linear = true;
    EXPECT_FLOAT_EQ(m.filtered(0.25f, 0.25f, 0.5f), 1.f - 0.75f * 0.75f);
}

TEST(RasterShadowFilter, LinearFilterSoftensTheShadowEdgeOnly) {
    std::string nearest = floor_and_cube(sun);
    std::string linear = nearest;
    linear.replace(linear.find(R"("bias": [2, 4])"), 14, R"("bias": [2, 4], "filter": "linear")");
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    req.samples = 1;
    comp::Image a = render_text(nearest, req), b = render_text(linear, req);
    int between = 0, differ = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x) {
            float p = a.at(x, y)[3], q = b.at(x, y)[3];
            differ += std::abs(p - q) > 1e-6f;
            between += q > 0.05f && q < 0.9f * p;
        }
    EXPECT_GT(differ, 0);
    EXPECT_LT(differ, 400);  // the edge of the ~100-pixel shadow, not the whole floor
    EXPECT_GT(between, 0);
}

TEST(RasterShadowMatte, CoverageIsTheBlockedShareOfTheDirectLight) {
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    req.samples = 1;
    comp::Image lum = render_text(floor_and_cube(sun), req);
    comp::Image cov = render_text(floor_and_cube(sun, R"(, "shadow_matte": "coverage")"), req);
    int full = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x) {
            float l = lum.at(x, y)[3], c = cov.at(x, y)[3];
            EXPECT_EQ(cov.at(x, y)[0], 0.f);
            if (l == 0) {
                EXPECT_EQ(c, 0.f) << x << "," << y;  // lit floor: nothing blocked
            }
            if (l > 0.5f) {
                // Under the cube all the sun's direct light is blocked: coverage 1, while the
                // luminance loss keeps the ambient part, D / (A + D) < 1.
                EXPECT_FLOAT_EQ(c, 1.f) << x << "," << y;
                EXPECT_LT(l, 0.99f);
                ++full;
            }
        }
    EXPECT_GT(full, 50);
}

TEST(RasterDither, TheSceneOptionReachesAnEightBitOutputOnly) {
    EXPECT_FALSE(parse_scene(emissive_quad(""), "s.json")->dither);
    EXPECT_TRUE(parse_scene(emissive_quad(R"(, "dither": true)"), "s.json")->dither);
    try {
        parse_scene(emissive_quad(R"(, "dither": 1)"), "s.json");
        ADD_FAILURE() << "a number for dither was accepted";
    } catch (const comp::Error& e) {
        EXPECT_NE(std::string(e.what()).find("s.json: dither: expected true or false"), std::string::npos) << e.what();
    }
    // A flat grey between two 8-bit sRGB codes (0.3 encodes to 148.9), written by the command.
    comp::test::TempDir dir("comp-raster-dither");
    auto scene = [&](const std::string& dither) {
        return R"({"image": {"width": 16, "height": 16}, "camera": {"ortho": {"left": 0, "right": 1, "bottom": 0, "top": 1}})" +
               dither + R"(, "objects": [{"type": "quad", "lit": false, "color": [0.3, 0.3, 0.3]}]})";
    };
    comp::test::write_text(dir.file("plain.json"), scene(""));
    comp::test::write_text(dir.file("dithered.json"), scene(R"(, "dither": true)"));
    for (const char* name : {"plain", "dithered"}) {
        for (const char* out : {".png", ".exr"}) {
            auto r = comp::test::run_comp({"-e", std::string("render(\"") + name + ".json\")", "-o",
                                           std::string(name) + out, "--data-type", out[1] == 'p' ? "uint8" : "float"},
                                          dir.path());
            ASSERT_EQ(r.status, 0) << r.err;
        }
    }
    EXPECT_NE(comp::test::slurp(dir.file("plain.png")), comp::test::slurp(dir.file("dithered.png")));
    EXPECT_EQ(comp::test::slurp(dir.file("plain.exr")), comp::test::slurp(dir.file("dithered.exr")));  // floats: never
}

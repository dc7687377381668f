// Textures (wrap, filters, mipmap LOD, environment modes) and the per-vertex shading modes.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>

#include "comp/raster/render.h"
#include "raster/shade.h"    // private: unit tests of the texture environment (apply_texture)
#include "raster/texture.h"  // private: unit tests of texture sampling (wrap modes, filters, LOD)
#include "support/scenes.h"

using namespace comp::raster;
using comp::test::render_text;

namespace {

// A 2 x 2 red/blue checker: texel (0,0) and (1,1) red, (1,0) and (0,1) blue.
Texture small_checker(Wrap w) {
    Texture t;
    t.levels = build_mipmaps(make_checker(2, 2, {1, 0, 0, 1}, {0, 0, 1, 1}));
    t.wrap_s = t.wrap_t = w;
    t.border = {0, 0.5f, 0, 0.5f};
    t.min_filter = Filter::Nearest;
    t.mag_filter = Filter::Nearest;
    return t;
}

const TexDerivs magnified{0.01f, 0, 0, 0.01f};  // a texel spans many pixels: lambda < 0

}  // namespace

TEST(RasterTexture, WrapModes) {
    // s = 1.25 is texel 2 on a 2-texel axis: repeat -> texel 0 (red), clamp_to_edge -> 1 (blue),
    // clamp_to_border -> the border colour.
    Vec4 r = sample_texture(small_checker(Wrap::Repeat), 1.25f, 0.25f, magnified);
    Vec4 e = sample_texture(small_checker(Wrap::ClampToEdge), 1.25f, 0.25f, magnified);
    Vec4 b = sample_texture(small_checker(Wrap::ClampToBorder), 1.25f, 0.25f, magnified);
    EXPECT_EQ(r.x, 1.f);
    EXPECT_EQ(r.z, 0.f);
    EXPECT_EQ(e.x, 0.f);
    EXPECT_EQ(e.z, 1.f);
    EXPECT_EQ(b.y, 0.5f);
    EXPECT_EQ(b.w, 0.5f);
}

TEST(RasterTexture, LinearFilterWeighsTexelCentres) {
    Texture t = small_checker(Wrap::Repeat);
    t.mag_filter = Filter::Linear;
    Vec4 centre = sample_texture(t, 0.25f, 0.25f, magnified);  // texel (0,0)'s centre: red exactly
    EXPECT_FLOAT_EQ(centre.x, 1.f);
    EXPECT_FLOAT_EQ(centre.z, 0.f);
    Vec4 mid = sample_texture(t, 0.5f, 0.25f, magnified);  // halfway to the blue texel
    EXPECT_FLOAT_EQ(mid.x, 0.5f);
    EXPECT_FLOAT_EQ(mid.z, 0.5f);
    // At s = 0 the left neighbour is texel -1: repeat wraps it to blue, clamp keeps red.
    EXPECT_FLOAT_EQ(sample_texture(t, 0.f, 0.25f, magnified).x, 0.5f);
    t.wrap_s = Wrap::ClampToEdge;
    EXPECT_FLOAT_EQ(sample_texture(t, 0.f, 0.25f, magnified).x, 1.f);
}

TEST(RasterTexture, LodFromDerivatives) {
    Texture t;
    t.levels = build_mipmaps(make_checker(64, 8, {1, 1, 1, 1}, {0, 0, 0, 1}));
    EXPECT_EQ(t.levels.size(), 7u);  // 64, 32, ..., 1
    // Half a texture unit per pixel on 64 texels = 32 texels per pixel: lambda = 5.
    EXPECT_FLOAT_EQ(texture_lod(t, {0.5f, 0, 0, 0.5f}), 5.f);
    // The larger footprint counts: 4 texels per pixel across, 1 down -> lambda = 2.
    EXPECT_FLOAT_EQ(texture_lod(t, {0, 4.f / 64, 1.f / 64, 0}), 2.f);
}

TEST(RasterTexture, MipmappingAveragesWhereNearestAliases) {
    // A 32 x 32 pixel quad showing 16.3 x 16.3 repeats of an 8 x 8 checker on 64 texels: 32.6
    // texels per pixel, lambda = 5.03; level 5 and 6 texels each average whole 4 x 4 blocks of
    // checks, exactly grey 0.5. Nearest sampling picks one texel per pixel: black or white.
    auto scene = [](const char* filter) {
        return std::string(R"({"image": {"width": 32, "height": 32},
          "camera": {"ortho": {"left": 0, "right": 32, "bottom": 0, "top": 32}},
          "objects": [{"type": "quad", "lit": false, "transform": [{"scale": 32}],
            "texture": {"checker": {"checks": 8, "size": 64}, "min_filter": ")") + filter + R"(",
                        "transform": [{"scale": 16.3}]}}]})";
    };
    comp::Image mip = render_text(scene("linear_mipmap_linear"));
    comp::Image nearest = render_text(scene("nearest"));
    std::set<float> nearest_values;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            EXPECT_NEAR(mip.at(x, y)[0], 0.5f, 1e-6) << x << "," << y;
            float v = nearest.at(x, y)[0];
            EXPECT_TRUE(v == 0.f || v == 1.f);
            nearest_values.insert(v);
        }
    EXPECT_EQ(nearest_values.size(), 2u);
}

TEST(RasterTexture, EnvironmentModes) {
    // Fragment (0.5, 0.5, 1) alpha 0.8; texel straight (1, 0, 0.5) alpha 0.5, premultiplied.
    Vec3 cf{0.5f, 0.5f, 1.f};
    Vec4 t{0.5f, 0.f, 0.25f, 0.5f};
    Vec4 r = apply_texture(TexEnv::Replace, {}, cf, 0.8f, t);
    EXPECT_FLOAT_EQ(r.x, 1.f);
    EXPECT_FLOAT_EQ(r.z, 0.5f);
    EXPECT_FLOAT_EQ(r.w, 0.5f);
    Vec4 m = apply_texture(TexEnv::Modulate, {}, cf, 0.8f, t);
    EXPECT_FLOAT_EQ(m.x, 0.5f);
    EXPECT_FLOAT_EQ(m.y, 0.f);
    EXPECT_FLOAT_EQ(m.z, 0.5f);
    EXPECT_FLOAT_EQ(m.w, 0.4f);
    Vec4 d = apply_texture(TexEnv::Decal, {}, cf, 0.8f, t);  // Cf (1 - At) + Ct At
    EXPECT_FLOAT_EQ(d.x, 0.25f + 0.5f);
    EXPECT_FLOAT_EQ(d.y, 0.25f);
    EXPECT_FLOAT_EQ(d.z, 0.5f + 0.25f);
    EXPECT_FLOAT_EQ(d.w, 0.8f);
    Vec4 b = apply_texture(TexEnv::Blend, {0.f, 1.f, 0.f}, cf, 0.8f, t);  // Cf (1 - Ct) + Cc Ct
    EXPECT_FLOAT_EQ(b.x, 0.f);
    EXPECT_FLOAT_EQ(b.y, 0.5f);
    EXPECT_FLOAT_EQ(b.z, 0.5f);
    EXPECT_FLOAT_EQ(b.w, 0.4f);
}

TEST(RasterShadingModes, GouraudInterpolatesVertexColoursFlatTakesTheLastVertex) {
    // A 32 x 32 quad under an ortho camera (world = pixels), lit by a close point light with
    // a purely diffuse material: c = max(n.L, 0) = 10 / |light - p| at each vertex.
    const int w = 32;
    auto scene = [](const char* shading) {
        return std::string(R"({"image": {"width": 32, "height": 32}, "ambient": [0, 0, 0],
          "camera": {"ortho": {"left": 0, "right": 32, "bottom": 0, "top": 32, "near": -20, "far": 20}},
          "lights": [{"type": "point", "position": [16, 8, 10]}],
          "objects": [{"type": "quad", "shading": ")") + shading + R"(", "transform": [{"scale": 32}],
                       "material": {"ambient": [0, 0, 0], "diffuse": [1, 1, 1]}}]})";
    };
    auto lit = [](double x, double y) {
        double dx = 16 - x, dy = 8 - y, dz = 10;
        return dz / std::sqrt(dx * dx + dy * dy + dz * dz);
    };
    comp::Image g = render_text(scene("gouraud")), fl = render_text(scene("flat")), ph = render_text(scene("phong"));
    // Pixel (20, 25): world (20.5, 32 - 25.5 = 6.5), below the diagonal: triangle
    // v0 (0,0), v1 (32,0), v2 (32,32) with weights l2 = y/32, l1 = (x - y)/32, l0 = 1 - x/32.
    double x = 20.5, y = 6.5;
    double l0 = 1 - x / w, l1 = (x - y) / w, l2 = y / w;
    double gouraud = l0 * lit(0, 0) + l1 * lit(32, 0) + l2 * lit(32, 32);
    EXPECT_NEAR(g.at(20, 25)[0], gouraud, 1e-5);
    EXPECT_NEAR(ph.at(20, 25)[0], lit(x, y), 1e-5);
    EXPECT_GT(std::abs(gouraud - lit(x, y)), 0.05);  // the two modes really differ here
    EXPECT_NEAR(fl.at(20, 25)[0], lit(32, 32), 1e-5);  // the provoking vertex v2
    EXPECT_NEAR(fl.at(3, 30)[0], lit(32, 32), 1e-5);
    EXPECT_NEAR(fl.at(3, 2)[0], lit(0, 32), 1e-5);     // the other triangle (v0, v2, v3): v3
}

TEST(RasterLights, EyeSpaceLightFollowsTheCamera) {
    // A light fixed to the camera at eye (0, 0, 0) equals a world light at the eye position.
    auto scene = [](const char* light) {
        return std::string(R"({"image": {"width": 32, "height": 32},
          "camera": {"perspective": {"fovy": 60, "near": 0.5, "far": 50}, "lookat": {"eye": [3, 2, 6], "at": [0, 0, 0]}},
          "lights": [)") + light + R"(],
          "objects": [{"type": "sphere", "material": "copper"}]})";
    };
    comp::Image eye = render_text(scene(R"({"type": "point", "position": [0, 0, 0], "space": "eye"})"));
    comp::Image world = render_text(scene(R"({"type": "point", "position": [3, 2, 6]})"));
    ASSERT_EQ(eye.data(), world.data());
    for (int y = eye.data().y0; y < eye.data().y1; ++y)
        for (int x = eye.data().x0; x < eye.data().x1; ++x) EXPECT_NEAR(eye.at(x, y)[0], world.at(x, y)[0], 1e-5);
}

TEST(RasterLights, PercentageCloserFilteringSoftensTheShadowEdge) {
    auto scene = [](int pcf) {
        return std::string(R"({"image": {"width": 64, "height": 64},
          "camera": {"perspective": {"fovy": 50, "near": 1, "far": 40}, "lookat": {"eye": [0, 6, 6], "at": [0, 0, 0]}},
          "lights": [{"type": "directional", "direction": [0.3, 1, 0.2], "shadow": {"size": 128, "bias": [2, 4], "pcf": )") +
               std::to_string(pcf) + R"(}}],
          "objects": [{"name": "Floor", "type": "quad", "material": "white_plastic",
                       "transform": [{"translate": [-5, 0, 5]}, {"rotate": [-90, 1, 0, 0]}, {"scale": 10}]},
                      {"type": "cube", "material": "gold", "transform": [{"translate": [0, 1, 0]}]}]})";
    };
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    req.samples = 1;
    auto count = [&](int pcf, int& hard, int& soft) {
        comp::Image img = render_text(scene(pcf), req);
        hard = soft = 0;
        for (int y = img.data().y0; y < img.data().y1; ++y)
            for (int x = img.data().x0; x < img.data().x1; ++x) {
                float a = img.at(x, y)[3];
                hard += a == 1.f;
                soft += a > 0.f && a < 1.f;
            }
    };
    int hard1, soft1, hard3, soft3;
    count(1, hard1, soft1);
    count(3, hard3, soft3);
    EXPECT_GT(hard1, 50);
    EXPECT_EQ(soft1, 0);   // one comparison: in or out
    EXPECT_GT(soft3, 10);  // nine: fractions along the edge
}

TEST(RasterTexture, TextureAlphaMakesAnObjectTransparent) {
    // A half-transparent red check and an opaque blue one, modulating a white unlit quad:
    // fragments are (alpha * rgb, alpha) per texel, and the object is blended, not written.
    std::string json = R"({"image": {"width": 16, "height": 16},
      "camera": {"ortho": {"left": 0, "right": 16, "bottom": 0, "top": 16}},
      "objects": [{"type": "quad", "lit": false, "transform": [{"scale": 16}],
        "texture": {"checker": {"checks": 2, "size": 2, "colors": [[1, 0, 0, 0.5], [0, 0, 1, 1]]},
                    "min_filter": "nearest", "mag_filter": "nearest"}}]})";
    auto scene = parse_scene(json, "test.json");
    EXPECT_TRUE(scene->objects[0].transparent);
    comp::Image img = render(*scene, {});
    // Pixel (2, 13) is near s = t = 0: the first colour. Pixel (12, 13) is the second.
    comp::Pixel red = img.at(2, 13), blue = img.at(12, 13);
    EXPECT_FLOAT_EQ(red[0], 0.5f);
    EXPECT_FLOAT_EQ(red[3], 0.5f);
    EXPECT_FLOAT_EQ(blue[2], 1.f);
    EXPECT_FLOAT_EQ(blue[3], 1.f);
}

TEST(RasterLights, SpotExponentAndAttenuationByHand) {
    // A spot at the origin shining down -z with exponent 8 onto the plane z = -4; diffuse only.
    std::string json = R"({"image": {"width": 32, "height": 32}, "ambient": [0, 0, 0],
      "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "lights": [{"type": "spot", "position": [0, 0, 0], "direction": [0, 0, -1], "cutoff": 40, "exponent": 8,
                  "attenuation": [0.5, 0.2, 0], "specular": [0, 0, 0]}],
      "objects": [{"type": "quad", "material": {"ambient": [0, 0, 0], "diffuse": [1, 1, 1]},
                   "transform": [{"translate": [-10, -10, -4]}, {"scale": 20}]}]})";
    comp::Image img = render_text(json);
    for (auto [px, py] : {std::pair{16, 16}, std::pair{20, 11}, std::pair{2, 2}}) {
        double x = ((px + 0.5) / 32 * 2 - 1) * 4, y = (1 - (py + 0.5) / 32 * 2) * 4, z = -4;
        double d = std::sqrt(x * x + y * y + z * z);
        double cos_angle = 4 / d;  // between the spot axis and the ray to the point
        double spot = cos_angle < std::cos(40 * M_PI / 180) ? 0 : std::pow(cos_angle, 8);
        double ndotl = 4 / d;      // the normal is +z, L points back to the origin
        double expect = spot / (0.5 + 0.2 * d) * ndotl;
        EXPECT_NEAR(img.at(px, py)[0], expect, 1e-5) << px << "," << py;
    }
    EXPECT_EQ(img.at(2, 2)[0], 0.f);  // outside the 40 degree cone
}

TEST(RasterLights, PointLightInsideTheSceneShadowsAllAround) {
    // A point light 2 above the middle of a 20 x 20 floor (so inside the scene's bounds: a
    // cube map), cubes at x = +-2 and z = -2 at height 1. Rays from the light through each
    // cube hit the floor at 4 units out, 63 degrees off the vertical: beyond any single
    // frustum aimed down, and in three different cube faces.
    std::string json = R"({"image": {"width": 96, "height": 96},
      "camera": {"perspective": {"fovy": 70, "near": 1, "far": 60}, "lookat": {"eye": [0, 9, 9], "at": [0, 0, 0]}},
      "lights": [{"name": "Bulb", "type": "point", "position": [0, 2, 0], "shadow": {"size": 512, "bias": [2, 4]}}],
      "objects": [{"name": "Floor", "type": "quad", "material": "white_plastic",
                   "transform": [{"translate": [-10, 0, 10]}, {"rotate": [-90, 1, 0, 0]}, {"scale": 20}]},
                  {"type": "cube", "material": "gold", "transform": [{"translate": [2, 1, 0]}]},
                  {"type": "cube", "material": "gold", "transform": [{"translate": [-2, 1, 0]}]},
                  {"type": "cube", "material": "gold", "transform": [{"translate": [0, 1, -2]}]}]})";
    RenderRequest req;
    req.pass = Pass::Shadow;
    req.objects = {"Floor"};
    req.samples = 1;
    comp::Image img = render_text(json, req);
    Mat4 proj = perspective(70, 1, 1, 60), view = look_at({0, 9, 9}, {0, 0, 0}, {0, 1, 0});
    auto alpha_at = [&](Vec3 p) {
        Vec4 c = proj * (view * Vec4(p, 1.f));
        int x = int(std::floor((c.x / c.w + 1) / 2 * 96)), y = int(std::floor((1 - c.y / c.w) / 2 * 96));
        return img.at(x, y)[3];
    };
    // Behind each cube as seen from the light: (+-4, 0, 0) and (0, 0, -4) are in shadow.
    EXPECT_GT(alpha_at({4, 0, 0}), 0.9f);
    EXPECT_GT(alpha_at({-4, 0, 0}), 0.9f);
    EXPECT_GT(alpha_at({0, 0, -4}), 0.9f);
    // Open floor in between, and right under the light.
    EXPECT_EQ(alpha_at({3, 0, 3}), 0.f);
    EXPECT_EQ(alpha_at({0, 0, 0.3f}), 0.f);
    EXPECT_EQ(alpha_at({-4, 0, 4}), 0.f);
}

// The batched sampler (eight fragments at once, lanes.h) gives each lane the bits that
// sample_texture() gives it alone: every filter and wrap mode, magnified and minified, on
// a power-of-two texture (masked wraps) and an odd-sized one, with partial batches.
TEST(RasterTexture, BatchedSamplingIsSampleTextureLaneByLane) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> coord(-2.5f, 2.5f), deriv(-0.2f, 0.2f), tiny(-1e-3f, 1e-3f);
    const Filter filters[] = {Filter::Nearest, Filter::Linear, Filter::NearestMipmapNearest,
                              Filter::LinearMipmapNearest, Filter::NearestMipmapLinear, Filter::LinearMipmapLinear};
    int lanes_checked = 0;
    for (int size : {64, 24})
        for (Wrap w : {Wrap::Repeat, Wrap::ClampToEdge, Wrap::ClampToBorder})
            for (Filter min : filters)
                for (Filter mag : {Filter::Nearest, Filter::Linear}) {
                    Texture t;
                    t.levels = build_mipmaps(make_checker(size, 6, {1, 0.5f, 0, 1}, {0, 0.2f, 1, 0.4f}));
                    t.wrap_s = t.wrap_t = w;
                    t.border = {0, 0.5f, 0, 0.5f};
                    t.min_filter = min, t.mag_filter = mag;
                    for (int round = 0; round < 40; ++round) {
                        const int n = 1 + round % 8;
                        float s[8], tt[8], d[4][8], rgba[4][8];
                        for (int j = 0; j < 8; ++j) {
                            s[j] = coord(rng), tt[j] = coord(rng);
                            for (int k = 0; k < 4; ++k) d[k][j] = round % 3 ? deriv(rng) : tiny(rng);
                        }
                        sample_texture_batch(t, s, tt, d, n, rgba);
                        for (int j = 0; j < n; ++j, ++lanes_checked) {
                            Vec4 e = sample_texture(t, s[j], tt[j], {d[0][j], d[1][j], d[2][j], d[3][j]});
                            for (int k = 0; k < 4; ++k)
                                ASSERT_EQ(std::bit_cast<std::uint32_t>(rgba[k][j]), std::bit_cast<std::uint32_t>(e[k]))
                                    << "size " << size << " lane " << j << " channel " << k;
                        }
                    }
                }
    EXPECT_GT(lanes_checked, 10000);
}

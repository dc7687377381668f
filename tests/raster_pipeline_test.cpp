// The rasterizer's geometry: fill rule, watertightness, clipping, perspective-correct
// interpolation, depth-test order independence and coverage as alpha.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/raster.h"  // private: unit tests of the rasterizer's setup and fill rule (emit_triangle, scan)
#include "raster/scene.h"   // private: scenes built in code (Scene, Object) for those units
#include "support/scenes.h"

using namespace comp::raster;
using comp::test::render_text;

namespace {

// A camera whose world units are pixels: x right, y up, (0,0) the bottom-left corner.
std::string pixel_scene(int w, int h, const std::string& objects, int samples = 1) {
    return R"({"image": {"width": )" + std::to_string(w) + R"(, "height": )" + std::to_string(h) +
           R"(}, "samples": )" + std::to_string(samples) + R"(, "camera": {"ortho": {"left": 0, "right": )" +
           std::to_string(w) + R"(, "bottom": 0, "top": )" + std::to_string(h) +
           R"(}}, "depth_test": false, "objects": [)" + objects + "]}";
}

// An additive rectangle: premultiplied (0.25, 0, 0, 0) adds 0.25 red wherever it is drawn,
// so a pixel drawn twice shows 0.5.
std::string additive_rect(double l, double r, double b, double t) {
    return R"({"type": "rect2d", "left": )" + std::to_string(l) + R"(, "right": )" + std::to_string(r) +
           R"(, "bottom": )" + std::to_string(b) + R"(, "top": )" + std::to_string(t) +
           R"(, "premultiplied": true, "color": [0.25, 0, 0, 0]})";
}

ClipVertex vertex(double x_px, double y_px, int w, int h) {
    // Raster position (y down) to clip coordinates with w = 1.
    ClipVertex v;
    v.clip = {float(x_px / w * 2 - 1), float(1 - y_px / h * 2), 0.f, 1.f};
    return v;
}

// The quad c[0..3] through a 90-degree perspective as two triangles (0 1 2 and 0 2 3), with
// one attribute: attr[i] at corner i.
TriangleList perspective_quad(const Vec3 (&c)[4], const float (&attr)[4], int w, int h) {
    const Mat4 proj = perspective(90, 1, 0.1f, 100);
    ClipVertex v[4];
    TriangleList list;
    list.n_attr = 1;
    for (int i = 0; i < 4; ++i) {
        v[i].clip = proj * Vec4(c[i], 1.f);
        v[i].attr[0] = attr[i];
    }
    ClipVertex a[3] = {v[0], v[1], v[2]}, b[3] = {v[0], v[2], v[3]};
    emit_triangle(list, a, {w, h}, Cull::None, 0);
    emit_triangle(list, b, {w, h}, Cull::None, 0);
    return list;
}

// How many pixels of an additive render (0.25 red per layer) are drawn; fails the test
// where one is drawn more than once.
int pixels_drawn_once(const comp::Image& img) {
    int count = 0;
    for (int y = img.data().y0; y < img.data().y1; ++y)
        for (int x = img.data().x0; x < img.data().x1; ++x) {
            float r = img.at(x, y)[0];
            EXPECT_TRUE(r == 0.f || r == 0.25f) << x << "," << y << " = " << r;
            count += r > 0;
        }
    return count;
}

}  // namespace

TEST(RasterFillRule, PixelCentreEdgesFollowTopLeft) {
    // A square whose edges pass exactly through pixel centres: x in [2.5, 5.5] covers the
    // centres 2.5, 3.5, 4.5 (left edge in, right edge out); world y in [2.5, 5.5] is raster
    // y in [h - 5.5, h - 2.5]: the top edge (h - 5.5) is in, the bottom one out.
    const int w = 16, h = 16;
    comp::Image img = render_text(pixel_scene(w, h, additive_rect(2.5, 5.5, 2.5, 5.5)));
    int count = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float r = img.at(x, y)[0];
            bool expect = x >= 2 && x <= 4 && y >= h - 6 && y <= h - 4;
            EXPECT_FLOAT_EQ(r, expect ? 0.25f : 0.f) << "pixel " << x << "," << y;
            count += r > 0;
        }
    EXPECT_EQ(count, 9);
}

TEST(RasterFillRule, SharedEdgesOnPixelCentresAreDrawnOnce) {
    // Four squares meeting at edges that run through pixel centres, drawn additively.
    const int w = 16, h = 16;
    std::string objs = additive_rect(2.5, 6.5, 2.5, 6.5) + "," + additive_rect(6.5, 10.5, 2.5, 6.5) + "," +
                       additive_rect(2.5, 6.5, 6.5, 10.5) + "," + additive_rect(6.5, 10.5, 6.5, 10.5);
    comp::Image img = render_text(pixel_scene(w, h, objs));
    int count = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float r = img.at(x, y)[0];
            EXPECT_TRUE(r == 0.f || r == 0.25f) << "pixel " << x << "," << y << " = " << r;
            count += r > 0;
        }
    EXPECT_EQ(count, 8 * 8);
}

TEST(RasterWatertight, FanAndGridCoverEachSampleOnce) {
    // A 13-triangle fan around a centre at a pixel centre, with rim vertices at irregular
    // sub-pixel positions, against the same convex polygon fanned from a rim vertex: each
    // sample is covered at most once, and both triangulations cover the same samples.
    const int w = 64, h = 64, n = 13;
    std::vector<ClipVertex> rim;
    for (int i = 0; i < n; ++i) {
        double a = 2 * M_PI * i / n + 0.1;
        double r = 25 + 0.37 * (i % 3);
        rim.push_back(vertex(32.5 + r * std::cos(a), 32.5 + r * std::sin(a), w, h));
    }
    ClipVertex centre = vertex(32.5, 32.5, w, h);
    TriangleList fan, fan2;
    for (int i = 0; i < n; ++i) {
        ClipVertex t[3] = {centre, rim[i], rim[(i + 1) % n]};
        emit_triangle(fan, t, {w, h}, Cull::None, 0);
    }
    for (int i = 1; i + 1 < n; ++i) {
        ClipVertex t[3] = {rim[0], rim[i], rim[i + 1]};
        emit_triangle(fan2, t, {w, h}, Cull::None, 0);
    }
    for (int ox : {128, 37, 250}) {
        std::vector<int> c1(w * h), c2(w * h);
        for (const auto& t : fan.tris) scan(t, {0, 0, w, h}, ox, 128, [&](int x, int y, auto, auto, auto) { ++c1[y * w + x]; });
        for (const auto& t : fan2.tris) scan(t, {0, 0, w, h}, ox, 128, [&](int x, int y, auto, auto, auto) { ++c2[y * w + x]; });
        int covered = 0;
        for (int k = 0; k < w * h; ++k) {
            EXPECT_LE(c1[k], 1) << "sample " << k << " drawn twice by the fan";
            EXPECT_LE(c2[k], 1);
            EXPECT_EQ(c1[k], c2[k]) << "sample " << k;
            covered += c1[k];
        }
        // The polygon's area is about pi * 25.4^2 = 2027 pixels.
        EXPECT_NEAR(covered, 2000, 60);
    }
}

TEST(RasterWatertight, SphereDrawnAdditivelyShowsEachPixelOnce) {
    // 32 x 16 sphere facets meeting at shared edges and poles; back faces culled.
    std::string json = R"({"image": {"width": 96, "height": 96}, "camera": {"perspective": {"fovy": 50, "near": 1, "far": 20},
        "lookat": {"eye": [0.3, 0.2, 5], "at": [0, 0, 0], "up": [0, 1, 0]}},
        "objects": [{"type": "sphere", "slices": 32, "stacks": 16, "cull": "back", "lit": false,
                     "premultiplied": true, "color": [0.25, 0, 0, 0],
                     "transform": [{"rotate": [30, 1, 0.5, 0]}]}]})";
    const int count = pixels_drawn_once(render_text(json));
    // The sphere's silhouette: radius 1 at distance ~5.01 seen through fovy 50 on 96 pixels.
    double rpix = std::tan(std::asin(1.0 / std::sqrt(5.0 * 5 + 0.13))) / std::tan(25 * M_PI / 180) * 48;
    EXPECT_NEAR(count, M_PI * rpix * rpix, 0.03 * M_PI * rpix * rpix);
}

TEST(RasterClip, TriangleCrossingBehindTheEye) {
    // One vertex behind the eye (z = +2), two in front. Without clipping in homogeneous space
    // the vertex behind would project through the origin to the wrong side of the image.
    // The reference: a ray through each pixel centre hits the triangle in front of the near plane.
    const int w = 64, h = 64;
    Scene s;
    s.width = w, s.height = h;
    s.camera.projection = perspective(90, 1, 0.5f, 100);
    Vec3 p[3] = {{-3, -1, -4}, {3, -1.5f, -4}, {0.5f, 1, 2}};
    Object o;
    auto mesh = std::make_shared<Mesh>();
    for (int i = 0; i < 3; ++i) {
        mesh->positions.push_back(p[i]);
        mesh->normals.push_back({0, 0, 1});
        mesh->uvs.push_back({});
        mesh->colors.push_back({1, 1, 1, 1});
    }
    mesh->triangles.push_back({0, 1, 2});
    o.mesh = mesh;
    o.lit = false;
    s.objects.push_back(o);
    RenderRequest req;
    req.pass = Pass::Matte;
    comp::Image img = render(s, req);
    Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
    int checked = 0, covered = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // The ray direction through the pixel centre (fovy 90: tan = 1).
            Vec3 d{float((x + 0.5) / w * 2 - 1), float(1 - (y + 0.5) / h * 2), -1.f};
            float t = dot(n, p[0]) / dot(n, d);
            Vec3 q = d * t;
            // Barycentric coordinates of the hit, with a margin so ambiguous pixels are skipped.
            double b[3];
            for (int i = 0; i < 3; ++i) b[i] = dot(cross(p[(i + 2) % 3] - p[(i + 1) % 3], q - p[(i + 1) % 3]), n) / dot(n, n);
            double m = std::min({b[0], b[1], b[2]});
            bool inside = t > 0 && m > 0 && q.z < -0.5f;
            if (std::abs(m) < 1e-3 || std::abs(q.z + 0.5f) < 1e-3) continue;
            ++checked;
            covered += inside;
            EXPECT_EQ(img.at(x, y)[3], inside ? 1.f : 0.f) << "pixel " << x << "," << y;
        }
    EXPECT_GT(checked, 4000);
    EXPECT_GT(covered, 500);
}

TEST(RasterInterpolation, PerspectiveCorrectOnARecedingQuad) {
    // A floor quad y = -1, x in [-1, 1], z from -1 (t = 0) to -11 (t = 1), seen from the origin.
    // The pixel row with centre ndc y sees the floor at z = -1 / (-y_ndc) (fovy 90), so
    // t = (-z - 1) / 10 analytically; an affine interpolation would be far off in between.
    const int w = 64, h = 64;
    const TriangleList list =
        perspective_quad({{-1, -1, -1}, {1, -1, -1}, {1, -1, -11}, {-1, -1, -11}}, {0, 0, 1, 1}, w, h);
    int checked = 0;
    double worst = 0;
    for (const auto& t : list.tris)
        scan(t, {0, 0, w, h}, 128, 128, [&](int x, int y, auto, auto, auto) {
            float got;
            interpolate(list, t, {double(x * subpixel + 128), double(y * subpixel + 128)}, {0, 1}, &got);
            double yn = 1 - (y + 0.5) / h * 2;
            double z = -1.0 / -yn;
            double expect = (-z - 1) / 10;
            // Vertices are snapped to 1/256 pixel, which moves the surface by up to half a
            // step: allow that shift times the analytic slope dt/dy = 1 / (320 y_ndc^2).
            double slack = 1.0 / (320 * yn * yn) / 512;
            worst = std::max(worst, std::abs(got - expect) - slack);
            ++checked;
        });
    EXPECT_GT(checked, 200);
    EXPECT_LT(worst, 1e-5);
}

TEST(RasterInterpolation, CheckerOnARecedingFloorChangesWhereTheMathSaysItDoes) {
    // The floor of the previous test as a scene quad: v = (-z - 1) / 10, and the texture
    // matrix scale [1, 2] makes t = 2v. A 2 x 2 checker with nearest filtering flips colour
    // every half unit of t. The row with centre ndc y sees the floor at z = 1 / y_ndc, so
    // each row's colour is known exactly; an affine interpolation would miss by many rows.
    std::string json = R"({"image": {"width": 64, "height": 64}, "camera": {"perspective": {"fovy": 90, "near": 0.1, "far": 100}},
      "objects": [{"type": "quad", "lit": false,
        "texture": {"checker": {"checks": 2, "size": 2, "colors": [[1, 0, 0], [0, 0, 1]]},
                    "min_filter": "nearest", "mag_filter": "nearest", "mode": "replace",
                    "transform": [{"scale": [1, 2]}]},
        "transform": [{"translate": [-1, -1, -1]}, {"rotate": [-90, 1, 0, 0]}, {"scale": [2, 10, 1]}]}]})";
    comp::Image img = render_text(json);
    int checked = 0;
    for (int y = 0; y < 64; ++y) {
        double yn = 1 - (y + 0.5) / 64 * 2;
        if (yn >= -1.0 / 11) continue;  // above the far edge of the floor
        double z = 1 / yn, t = 2 * (-z - 1) / 10;
        double half_units = t * 2;
        if (std::abs(half_units - std::round(half_units)) < 0.02) continue;  // on a boundary
        bool red = (int(std::floor(half_units)) % 2) == 0;
        comp::Pixel p = img.at(31, y);
        EXPECT_EQ(p[0], red ? 1.f : 0.f) << "row " << y << " t=" << t;
        EXPECT_EQ(p[2], red ? 0.f : 1.f) << "row " << y << " t=" << t;
        ++checked;
    }
    EXPECT_GT(checked, 25);
}

TEST(RasterDepth, OpaqueDrawOrderDoesNotMatter) {
    // Three intersecting opaque objects: every permutation of their order gives the same image.
    std::string objs[3] = {
        R"({"type": "cube", "material": "gold", "transform": [{"rotate": [30, 1, 1, 0]}, {"scale": 1.6}]})",
        R"({"type": "sphere", "material": "ruby", "transform": [{"translate": [0.5, 0.2, 0.3]}]})",
        R"({"type": "quad", "material": "jade", "transform": [{"translate": [-1.5, -1.5, 0.1]}, {"rotate": [20, 0, 1, 0]}, {"scale": 3}]})"};
    auto scene = [&](int a, int b, int c) {
        return R"({"image": {"width": 64, "height": 64}, "samples": 4,
          "camera": {"perspective": {"fovy": 50, "near": 1, "far": 20}, "lookat": {"eye": [1, 2, 6], "at": [0, 0, 0]}},
          "lights": [{"type": "point", "position": [3, 4, 5]}], "objects": [)" +
               objs[a] + "," + objs[b] + "," + objs[c] + "]}";
    };
    comp::Image ref = render_text(scene(0, 1, 2));
    int perm[5][3] = {{0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (auto& p : perm) {
        comp::Image img = render_text(scene(p[0], p[1], p[2]));
        ASSERT_EQ(img.data(), ref.data());
        for (int y = ref.data().y0; y < ref.data().y1; ++y)
            for (int x = ref.data().x0; x < ref.data().x1; ++x)
                for (int c = 0; c < 4; ++c) ASSERT_EQ(img.at(x, y)[c], ref.at(x, y)[c]) << x << "," << y;
    }
}

TEST(RasterCoverage, HalfPlaneEdgeCoverageIsItsAreaWithinOneOverSamples) {
    // A vertical edge at x = 10 + f: pixel 10 is covered by the fraction 1 - f of its area.
    // The n-rooks pattern puts every sample in its own column, so the measured coverage is
    // within 1/n of the exact area; likewise a horizontal edge.
    for (int n : {1, 4, 16, 64}) {
        for (double f : {0.1, 0.3, 0.55, 0.8, 0.97}) {
            comp::Image v = render_text(pixel_scene(20, 4, R"({"type": "rect2d", "left": )" + std::to_string(10 + f) +
                                                               R"(, "right": 19, "bottom": 0, "top": 4})", n));
            EXPECT_NEAR(v.at(10, 1)[3], 1 - f, 1.0 / n + 1e-6) << "n=" << n << " f=" << f;
            EXPECT_FLOAT_EQ(v.at(11, 1)[3], 1.f);
            comp::Image hz = render_text(pixel_scene(4, 20, R"({"type": "rect2d", "left": 0, "right": 4, "bottom": )" +
                                                               std::to_string(10 + f) + R"(, "top": 19})", n));
            // World y = 10 + f is raster y = 10 - f: row 9 (y in [9, 10]) is covered by 1 - f.
            EXPECT_NEAR(hz.at(1, 9)[3], 1 - f, 1.0 / n + 1e-6) << "n=" << n << " f=" << f;
        }
    }
}

TEST(RasterCoverage, SlantedEdgeCoverageConvergesWithSamples) {
    // A half-plane below the line y = 0.37 x + 3.1 (world, pixel units). For each pixel crossed
    // by the edge the exact covered area is an integral; a k x k stratified pattern errs by at
    // most the cells the edge crosses, (2k - 1) / n.
    auto exact = [](int px, int py_world) {
        // Area of {(x, y) in the pixel square: y < 0.37 x + 3.1}, integrating over x.
        double area = 0;
        const int steps = 4000;
        for (int i = 0; i < steps; ++i) {
            double x = px + (i + 0.5) / steps;
            double yl = 0.37 * x + 3.1 - py_world;
            area += std::clamp(yl, 0.0, 1.0) / steps;
        }
        return area;
    };
    for (int n : {4, 16, 64}) {
        int k = int(std::lround(std::sqrt(n)));
        // A 60 x 60 quad hanging below the x axis, turned so its top edge has slope 0.37 and
        // lifted by 3.1: inside the 16 x 16 frame it is exactly the half-plane.
        std::string quad = R"({"type": "quad", "lit": false, "transform": [{"translate": [0, 3.1, 0]},
             {"rotate": [)" + std::to_string(std::atan(0.37) * 180 / M_PI) + R"(, 0, 0, 1]},
             {"translate": [-30, -60, 0]}, {"scale": 60}]})";
        comp::Image img = render_text(pixel_scene(16, 16, quad, n));
        double worst = 0;
        for (int px = 0; px < 16; ++px)
            for (int py_world = 0; py_world < 16; ++py_world) {
                double e = exact(px, py_world);
                double got = img.at(px, 15 - py_world)[3];
                worst = std::max(worst, std::abs(got - e));
            }
        EXPECT_LE(worst, double(2 * k - 1) / n + 1e-3) << "n=" << n;
    }
}

TEST(RasterRender, DataWindowIsTheCoveredBox) {
    comp::Image img = render_text(pixel_scene(64, 32, R"({"type": "rect2d", "left": 10.2, "right": 20.7, "bottom": 3.5, "top": 8.1})"));
    EXPECT_EQ(img.display(), (comp::Box{0, 0, 64, 32}));
    // Pixels 10..20 in x; raster y from 32 - 8.1 = 23.9 to 28.5: rows 23..28.
    EXPECT_EQ(img.data(), (comp::Box{10, 23, 21, 29}));
}

TEST(RasterWatertight, CappedCylinderDrawnAdditivelyShowsEachPixelOnce) {
    // Side quads, cap fans and the rims they share; back faces culled.
    std::string json = R"({"image": {"width": 96, "height": 96}, "camera": {"perspective": {"fovy": 50, "near": 1, "far": 20},
        "lookat": {"eye": [2, 3, 5], "at": [0, 0, 0.5], "up": [0, 0, 1]}},
        "objects": [{"type": "cylinder", "base": 1, "top": 0.6, "height": 1.5, "slices": 24, "stacks": 3,
                     "cull": "back", "lit": false, "premultiplied": true, "color": [0.25, 0, 0, 0]}]})";
    const int count = pixels_drawn_once(render_text(json));
    EXPECT_GT(count, 500);
}

TEST(RasterClip, GuardBandClippingKeepsCoverageAndAttributes) {
    // A quad 2000 units wide at z = -5 reaches far past the guard band (|x| <= 2w) on every
    // side and is cut there. The whole frame must still be covered exactly once, and the
    // attributes of the cut polygon must still be the plane's: s = (x + 1000) / 2000.
    const int w = 32, h = 32;
    const TriangleList list =
        perspective_quad({{-1000, -1000, -5}, {1000, -1000, -5}, {1000, 1000, -5}, {-1000, 1000, -5}}, {0, 1, 1, 0}, w, h);
    std::vector<int> count(w * h);
    double worst = 0;
    for (const auto& t : list.tris)
        scan(t, {0, 0, w, h}, 128, 128, [&](int x, int y, auto, auto, auto) {
            ++count[y * w + x];
            float got;
            interpolate(list, t, {double(x * subpixel + 128), double(y * subpixel + 128)}, {0, 1}, &got);
            double xe = ((x + 0.5) / w * 2 - 1) * 5;  // the plane point seen through this pixel
            worst = std::max(worst, std::abs(got - (xe + 1000) / 2000));
        });
    for (int k = 0; k < w * h; ++k) EXPECT_EQ(count[k], 1) << "pixel " << k;
    EXPECT_LT(worst, 1e-6);
}

TEST(RasterCoverage, SamplePatternsAreStratified) {
    for (int n = 1; n <= 64; ++n) {
        auto p = sample_pattern(n);
        ASSERT_EQ(int(p.size()), n);
        std::set<int> xs, ys;
        for (auto [x, y] : p) {
            EXPECT_GE(x, 0);
            EXPECT_LT(x, 256);
            EXPECT_GE(y, 0);
            EXPECT_LT(y, 256);
            xs.insert(x);
            ys.insert(y);
        }
        // n-rooks: every sample in its own column and row of the n x n sub-grid.
        EXPECT_EQ(int(xs.size()), n);
        EXPECT_EQ(int(ys.size()), n);
        for (auto [x, y] : p) {
            (void)y;
            if (n > 1) {
                EXPECT_EQ(x * n / 256, int(std::distance(xs.begin(), xs.find(x)))) << "n=" << n;
            }
        }
    }
    EXPECT_EQ(sample_pattern(1)[0], (std::array<int, 2>{128, 128}));  // the pixel centre
}

TEST(RasterCoverage, AntialiasedEdgesHaveNoHalo) {
    // Coverage is resolved in premultiplied space: every pixel of an unlit (0.2, 0.6, 1.0)
    // disc, edges included, is exactly alpha * colour, so it composites over any background
    // without a dark (or light) fringe.
    std::string json = R"({"image": {"width": 48, "height": 48}, "samples": 16,
      "camera": {"perspective": {"fovy": 40, "near": 1, "far": 20}, "lookat": {"eye": [0, 0, 6], "at": [0, 0, 0]}},
      "objects": [{"type": "sphere", "lit": false, "color": [0.2, 0.6, 1.0, 1]}]})";
    comp::Image img = render_text(json);
    int partial = 0;
    for (int y = img.data().y0; y < img.data().y1; ++y)
        for (int x = img.data().x0; x < img.data().x1; ++x) {
            comp::Pixel p = img.at(x, y);
            partial += p[3] > 0 && p[3] < 1;
            EXPECT_NEAR(p[0], 0.2f * p[3], 1e-6);
            EXPECT_NEAR(p[1], 0.6f * p[3], 1e-6);
            EXPECT_NEAR(p[2], 1.0f * p[3], 1e-6);
        }
    EXPECT_GT(partial, 40);  // the silhouette really is anti-aliased
}

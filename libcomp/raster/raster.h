// comp::raster — the triangle pipeline after the vertex stage: clipping in homogeneous clip
// space, the perspective divide, the viewport, snapping to a fixed-point grid, culling and
// scan conversion with edge functions and the top-left fill rule.
//
// Coordinates: window x grows right, raster y grows DOWN (row 0 is the top of the image,
// so y is flipped from GL window coordinates); a pixel (px, py) has its centre at
// (px + 1/2, py + 1/2). Vertices are snapped to 1/256 pixel and edge functions are exact
// 64-bit integers, so an edge shared by two triangles is evaluated identically by both and
// every sample on it belongs to exactly one of them (watertight, nothing drawn twice).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "comp/image.h"
#include "raster/math.h"
#include "raster/scene.h"

namespace comp::raster {

inline constexpr int subpixel_bits = 8;
inline constexpr std::int64_t subpixel = std::int64_t(1) << subpixel_bits;  // grid steps per pixel
inline constexpr int max_attrs = 16 + 3 * max_lights;
// Clip planes for x and y sit at |x| = guard * w: a triangle is cut there only when it reaches
// far outside the frame (a guard band), which keeps snapped coordinates small and exact.
inline constexpr float guard_band = 2.f;

struct ClipVertex {
    Vec4 clip;
    std::array<float, max_attrs> attr{};
};

// An edge function E(x, y) = a*x + b*y + c over the 1/256 grid, positive inside.
struct Edge {
    std::int64_t a, b, c;
    bool top_left;  // a sample exactly on this edge belongs to the triangle
    std::int64_t at(std::int64_t x, std::int64_t y) const { return a * x + b * y + c; }
    bool inside(std::int64_t e) const { return e > 0 || (e == 0 && top_left); }
};

// A triangle ready for scan conversion, oriented so its edge functions are positive inside.
struct Triangle {
    std::int64_t x[3], y[3];  // snapped window position, in 1/256 pixel
    float z[3];               // window depth in [0, 1]
    float inv_w[3];           // 1/w_clip, for perspective-correct interpolation
    std::int64_t area2;       // twice the area in grid units squared, > 0
    double inv_area;          // 1 / area2, once per triangle rather than per fragment
    std::array<Edge, 3> edge; // set up once (edges()), used by every sample
    bool front;               // counter-clockwise in GL window space (glFrontFace(GL_CCW))
    int object;               // index into the caller's object list
    Box bounds;               // the pixels whose samples it may cover (clipped to the frame)
    std::uint32_t attr;       // offset of its 3 x n_attr attributes (already times 1/w)
};

struct TriangleList {
    int n_attr = 0;
    std::vector<Triangle> tris;
    // Each triangle's attributes over w, rounded to float as the vertex stage computes them and
    // kept as doubles, which interpolation reads without converting each fragment.
    std::vector<double> attrs;
    Box bounds;  // hull of the triangles' bounds
};

struct Viewport {
    int width = 0, height = 0;
};

// Clips the triangle (near and far planes exactly, x and y at the guard band), projects it
// and appends the pieces that survive culling. v[0..2] are in the order the mesh gives them.
void emit_triangle(TriangleList& out, const ClipVertex v[3], Viewport vp, Cull cull, int object);

// Edge i is the one opposite vertex i, so E_i / area2 is the barycentric weight of vertex i.
std::array<Edge, 3> edges(const Triangle& t);

// Calls f(px, py, e0, e1, e2) for every pixel in `box` whose sample at offset (ox, oy)
// (in 1/256 pixel, 0..255) lies inside the triangle.
template <class F>
void scan(const Triangle& t, const Box& box, int ox, int oy, F&& f) {
    Box b = intersect(t.bounds, box);
    if (b.empty()) return;
    const auto& e = t.edge;
    std::int64_t sx0 = std::int64_t(b.x0) * subpixel + ox;
    for (int py = b.y0; py < b.y1; ++py) {
        std::int64_t sy = std::int64_t(py) * subpixel + oy;
        std::int64_t w0 = e[0].at(sx0, sy), w1 = e[1].at(sx0, sy), w2 = e[2].at(sx0, sy);
        // One pixel to the right changes each edge function by a * 256.
        std::int64_t d0 = e[0].a * subpixel, d1 = e[1].a * subpixel, d2 = e[2].a * subpixel;
        for (int px = b.x0; px < b.x1; ++px, w0 += d0, w1 += d1, w2 += d2)
            if (e[0].inside(w0) && e[1].inside(w1) && e[2].inside(w2)) f(px, py, w0, w1, w2);
    }
}

// A point on the 1/256 grid (a sample position, or one a fraction of a pixel beside it).
struct GridPoint {
    double x, y;
};

// Attributes first .. first + count - 1 of the list's n_attr.
struct AttrRange {
    int first, count;
};

// Perspective-correct attributes at grid point `at`: out[k] for the k-th attribute of range.
// The weights l_i = E_i / area2 are linear in the window; attributes over w are too, so
// a = sum(l_i a_i / w_i) / sum(l_i / w_i).
void interpolate(const TriangleList& list, const Triangle& t, GridPoint at, AttrRange range, float* out);
// The same from the edge functions' values there (exact integers, as scan() gives them).
void interpolate_edges(const TriangleList& list, const Triangle& t, const std::int64_t e[3], AttrRange range, float* out);
// interpolate_edges() for eight samples of t at once (their edge values e[i][lane], exact
// integers held in doubles), with the same arithmetic in each lane: out[k][lane] is
// attribute range.first + k there.
void interpolate_batch(const TriangleList& list, const Triangle& t, const double (*e)[8], AttrRange range,
                       float (*out)[8]);
// The edge functions' values at grid point (sx, sy).
inline void edge_values(const Triangle& t, std::int64_t sx, std::int64_t sy, std::int64_t e[3]) {
    for (int i = 0; i < 3; ++i) e[i] = t.edge[i].at(sx, sy);
}
// Window depth at (sx, sy): linear in window space, as OpenGL interpolates it.
inline float depth_at(const Triangle& t, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
    return float((double(e0) * t.z[0] + double(e1) * t.z[1] + double(e2) * t.z[2]) * t.inv_area);
}
// max(|dz/dx|, |dz/dy|) per pixel: the slope glPolygonOffset's factor multiplies.
float depth_slope(const Triangle& t);

// Sample offsets inside a pixel, in 1/256 pixel. 1 sample: the centre (plain aliased GL).
// n = k*k: a k x k grid of cells with one sample each, also in distinct rows and columns
// (an "n-rooks" stratified pattern), so an axis-aligned edge is measured to within 1/n.
// Other n: n-rooks on a rotated lattice.
std::vector<std::array<int, 2>> sample_pattern(int n);

}  // namespace comp::raster

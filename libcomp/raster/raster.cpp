// comp::raster — clipping, triangle setup and the fill rule.
#include "raster/raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "raster/lanes.h"

namespace comp::raster {

namespace {

constexpr int max_poly = 12;  // a triangle cut by 6 planes has at most 9 corners
constexpr double max_window = double(1 << 20);  // pixels: keeps edge products far from 2^63

// Signed distance to a clip plane, >= 0 inside. Planes: near z >= -w, far z <= w,
// and the guard-band sides |x|, |y| <= guard * w.
float plane_distance(const Vec4& c, int plane) {
    switch (plane) {
        case 0: return c.z + c.w;
        case 1: return c.w - c.z;
        case 2: return c.x + guard_band * c.w;
        case 3: return guard_band * c.w - c.x;
        case 4: return c.y + guard_band * c.w;
        default: return guard_band * c.w - c.y;
    }
}

// Sutherland-Hodgman against one plane. The crossing point is always computed from the
// inside vertex towards the outside one, so the two triangles sharing an edge cut it at
// bit-identical points and stay watertight after clipping.
int clip_plane(const ClipVertex* in, int n, ClipVertex* out, int plane, int n_attr) {
    int m = 0;
    for (int i = 0; i < n; ++i) {
        const ClipVertex& a = in[i];
        const ClipVertex& b = in[(i + 1) % n];
        float da = plane_distance(a.clip, plane), db = plane_distance(b.clip, plane);
        if (da >= 0) out[m++] = a;
        if ((da >= 0) != (db >= 0)) {
            const ClipVertex& s = da >= 0 ? a : b;  // inside
            const ClipVertex& o = da >= 0 ? b : a;  // outside
            float ds = da >= 0 ? da : db, dout = da >= 0 ? db : da;
            float t = ds / (ds - dout);
            ClipVertex& r = out[m++];
            for (int k = 0; k < 4; ++k) r.clip[k] = s.clip[k] + t * (o.clip[k] - s.clip[k]);
            for (int k = 0; k < n_attr; ++k) r.attr[k] = s.attr[k] + t * (o.attr[k] - s.attr[k]);
        }
    }
    return m;
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
    std::int64_t q = a / b;
    return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

struct WindowVertex {
    std::int64_t x, y;
    float z, inv_w;
    const float* attr;
};

void setup(TriangleList& out, std::array<WindowVertex, 3> v, Viewport vp, Cull cull, int object) {
    // Twice the signed area with raster y pointing down: positive means clockwise on
    // screen, which is clockwise in GL window space too, i.e. a back face (GL_CCW is front).
    std::int64_t area2 = (v[2].x - v[1].x) * (v[0].y - v[1].y) - (v[2].y - v[1].y) * (v[0].x - v[1].x);
    if (area2 == 0) return;  // degenerate after snapping: covers no sample
    bool front = area2 < 0;
    if ((cull == Cull::Back && !front) || (cull == Cull::Front && front)) return;
    if (area2 < 0) {
        std::swap(v[1], v[2]);  // orient so the edge functions are positive inside
        area2 = -area2;
    }
    Triangle t;
    std::int64_t xmin = v[0].x, xmax = v[0].x, ymin = v[0].y, ymax = v[0].y;
    for (int i = 0; i < 3; ++i) {
        t.x[i] = v[i].x;
        t.y[i] = v[i].y;
        t.z[i] = v[i].z;
        t.inv_w[i] = v[i].inv_w;
        xmin = std::min(xmin, v[i].x), xmax = std::max(xmax, v[i].x);
        ymin = std::min(ymin, v[i].y), ymax = std::max(ymax, v[i].y);
    }
    t.area2 = area2;
    t.inv_area = 1.0 / double(area2);
    t.edge = edges(t);
    t.front = front;
    t.object = object;
    // Pixel px holds samples px*256 + [0, 255]: it can be covered iff that span meets [min, max].
    Box b{int(floor_div(xmin, subpixel)), int(floor_div(ymin, subpixel)), int(floor_div(xmax, subpixel)) + 1,
          int(floor_div(ymax, subpixel)) + 1};
    t.bounds = intersect(b, Box{0, 0, vp.width, vp.height});
    if (t.bounds.empty()) return;
    t.attr = std::uint32_t(out.attrs.size());
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < out.n_attr; ++k) out.attrs.push_back(double(v[i].attr[k] * v[i].inv_w));
    out.tris.push_back(t);
    out.bounds = hull(out.bounds, t.bounds);
}

}  // namespace

void emit_triangle(TriangleList& out, const ClipVertex v[3], Viewport vp, Cull cull, int object) {
    ClipVertex a[max_poly], b[max_poly];
    int n = 3;
    for (int i = 0; i < 3; ++i) a[i] = v[i];
    // Only clip when some vertex is outside a plane: most triangles pass untouched.
    for (int plane = 0; plane < 6; ++plane) {
        bool any_out = false;
        for (int i = 0; i < n; ++i) any_out |= plane_distance(a[i].clip, plane) < 0;
        if (!any_out) continue;
        n = clip_plane(a, n, b, plane, out.n_attr);
        std::copy(b, b + n, a);
        if (n < 3) return;
    }
    // Perspective divide and viewport; raster y = (1 - y_ndc) / 2 * height flips GL's y-up.
    WindowVertex w[max_poly];
    for (int i = 0; i < n; ++i) {
        double iw = 1.0 / double(a[i].clip.w);
        double xn = a[i].clip.x * iw, yn = a[i].clip.y * iw, zn = a[i].clip.z * iw;
        double xw = (xn + 1.0) * 0.5 * vp.width, yw = (1.0 - yn) * 0.5 * vp.height;
        // Clipped to the guard band, a vertex lies within a few frames of the window; NaN or
        // a huge value means w = 0 or input that overflowed: drop the triangle rather than
        // convert it to an integer (undefined) and overflow the edge functions.
        if (!(std::abs(xw) < max_window && std::abs(yw) < max_window)) return;
        w[i] = {std::llround(xw * double(subpixel)), std::llround(yw * double(subpixel)),
                float(std::clamp((zn + 1.0) * 0.5, 0.0, 1.0)), float(iw), a[i].attr.data()};
    }
    // The clipped polygon is convex: a fan from its first corner.
    for (int i = 1; i + 1 < n; ++i) setup(out, {w[0], w[i], w[i + 1]}, vp, cull, object);
}

std::array<Edge, 3> edges(const Triangle& t) {
    std::array<Edge, 3> e;
    for (int i = 0; i < 3; ++i) {
        int j = (i + 1) % 3, k = (i + 2) % 3;  // edge j -> k, opposite vertex i
        std::int64_t dx = t.x[k] - t.x[j], dy = t.y[k] - t.y[j];
        // E(p) = dx * (p.y - y_j) - dy * (p.x - x_j): positive to the inside (area2 > 0).
        e[i].a = -dy;
        e[i].b = dx;
        e[i].c = dy * t.x[j] - dx * t.y[j];
        // Top-left rule, y down: a left edge goes up the screen (dy < 0); a top edge is
        // horizontal with the inside below it (dx > 0). Samples on them are inside.
        e[i].top_left = dy < 0 || (dy == 0 && dx > 0);
    }
    return e;
}

void interpolate(const TriangleList& list, const Triangle& t, GridPoint at, AttrRange range, float* out) {
    std::int64_t e[3];
    edge_values(t, std::int64_t(at.x), std::int64_t(at.y), e);
    interpolate_edges(list, t, e, range, out);
}

// The edge values are exact integers, far below 2^53 inside the guard band, so converting
// them gives the same weights as evaluating the edge functions in double. Two attributes at
// a time in vector registers: each lane does the scalar arithmetic, so the result is the same.
COMP_RASTER_HOT void interpolate_edges(const TriangleList& list, const Triangle& t, const std::int64_t e[3], AttrRange range, float* out) {
    typedef double v2d __attribute__((vector_size(16)));
    double l[3], q = 0;
    for (int i = 0; i < 3; ++i) {
        l[i] = double(e[i]) * t.inv_area;
        q += l[i] * t.inv_w[i];
    }
    double iq = 1.0 / q;
    const int stride = list.n_attr;
    const double* a0 = list.attrs.data() + t.attr + range.first;
    const double *a1 = a0 + stride, *a2 = a1 + stride;
    const v2d l0{l[0], l[0]}, l1{l[1], l[1]}, l2{l[2], l[2]}, vq{iq, iq};
    int k = 0;
    for (; k + 2 <= range.count; k += 2) {
        v2d x0, x1, x2;
        std::memcpy(&x0, a0 + k, sizeof x0), std::memcpy(&x1, a1 + k, sizeof x1), std::memcpy(&x2, a2 + k, sizeof x2);
        v2d r = (l0 * x0 + l1 * x1 + l2 * x2) * vq;
        out[k] = float(r[0]), out[k + 1] = float(r[1]);
    }
    for (; k < range.count; ++k) out[k] = float((l[0] * a0[k] + l[1] * a1[k] + l[2] * a2[k]) * iq);
}

COMP_RASTER_HOT void interpolate_batch(const TriangleList& list, const Triangle& t, const double (*e)[8],
                                       AttrRange range, float (*out)[8]) {
    const int stride = list.n_attr;
    const double* a0 = list.attrs.data() + t.attr + range.first;
    const double *a1 = a0 + stride, *a2 = a1 + stride;
    for (int half = 0; half < 2; ++half) {  // lanes 0-3, then 4-7: four doubles a register
        const int h = 4 * half;
        D4 l[3], q{};
        for (int i = 0; i < 3; ++i) {
            D4 ei;
            std::memcpy(&ei, e[i] + h, sizeof ei);
            l[i] = ei * t.inv_area;
            q += l[i] * double(t.inv_w[i]);
        }
        const D4 iq = 1.0 / q;
        for (int k = 0; k < range.count; ++k) {
            D4 r = (l[0] * a0[k] + l[1] * a1[k] + l[2] * a2[k]) * iq;
            F4 r4 = __builtin_convertvector(r, F4);
            std::memcpy(out[k] + 4 * half, &r4, sizeof r4);
        }
    }
}

float depth_slope(const Triangle& t) {
    // z is a plane over the window: z = z0 + dzdx (x - x0) + dzdy (y - y0), with x, y in pixels.
    double x1 = double(t.x[1] - t.x[0]) / subpixel, y1 = double(t.y[1] - t.y[0]) / subpixel;
    double x2 = double(t.x[2] - t.x[0]) / subpixel, y2 = double(t.y[2] - t.y[0]) / subpixel;
    double z1 = t.z[1] - t.z[0], z2 = t.z[2] - t.z[0];
    double det = x1 * y2 - x2 * y1;
    if (det == 0) return 0.f;
    double dzdx = (z1 * y2 - z2 * y1) / det, dzdy = (x1 * z2 - x2 * z1) / det;
    return float(std::max(std::abs(dzdx), std::abs(dzdy)));
}

std::vector<std::array<int, 2>> sample_pattern(int n) {
    std::vector<std::array<int, 2>> r;
    auto snap = [](double f) { return std::clamp(int(std::floor(f * double(subpixel))), 0, int(subpixel) - 1); };
    if (n <= 1) return {{int(subpixel) / 2, int(subpixel) / 2}};
    int k = int(std::lround(std::sqrt(double(n))));
    if (k * k == n) {
        // Cell (i, j) of the k x k grid; inside it the sample sits in sub-column j and
        // sub-row i, so all n samples have distinct x and distinct y.
        for (int j = 0; j < k; ++j)
            for (int i = 0; i < k; ++i)
                r.push_back({snap((i + (j + 0.5) / k) / k), snap((j + (i + 0.5) / k) / k)});
        return r;
    }
    // A rank-1 lattice: sample i at ((i + 1/2) / n, ((g i) mod n + 1/2) / n) with g coprime to n
    // near n / golden ratio, which spreads the points evenly in both directions.
    int g = std::max(1, int(std::lround(n * 0.618034)));
    auto gcd = [](int a, int b) { while (b) { int t = a % b; a = b; b = t; } return a; };
    while (gcd(g, n) != 1) ++g;
    for (int i = 0; i < n; ++i) r.push_back({snap((i + 0.5) / n), snap(((std::int64_t(g) * i) % n + 0.5) / n)});
    return r;
}

}  // namespace comp::raster

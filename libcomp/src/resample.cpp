// comp — separable resampling (resample.h). Each axis is one table of weights per destination
// pixel, computed once: the filter is stretched by the shrink factor when shrinking (so every
// source pixel is seen, as OpenImageIO and Nuke do), and the weights of each destination pixel
// are divided by their sum, so a constant stays constant. Premultiplied values are filtered
// as they are, so colour never bleeds out of transparent pixels.
#include "resample.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <vector>

#include "comp/error.h"

namespace comp::detail {
namespace {

constexpr double pi = 3.14159265358979323846;

double sinc(double x) { return x == 0 ? 1.0 : std::sin(pi * x) / (pi * x); }

// Half the filter's width, in source pixels at scale 1.
double radius(ResampleFilter f) {
    switch (f) {
        case ResampleFilter::Lanczos3: return 3;
        case ResampleFilter::Mitchell: return 2;
    }
    return 1;
}

double weight(ResampleFilter f, double x) {
    x = std::abs(x);
    switch (f) {
        case ResampleFilter::Lanczos3: return x < 3 ? sinc(x) * sinc(x / 3) : 0;
        case ResampleFilter::Mitchell: {
            // Mitchell & Netravali (1988), B = C = 1/3.
            constexpr double B = 1.0 / 3, C = 1.0 / 3;
            if (x < 1) return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x + (6 - 2 * B)) / 6;
            if (x < 2)
                return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x + (8 * B + 24 * C)) / 6;
            return 0;
        }
    }
    return 0;
}

// One axis: a frame of `from` pixels starting at `origin` mapped onto `to` pixels from 0.
struct Axis {
    int origin, from, to;
    double scale;    // destination pixel x has its centre at source origin + (x + 0.5) / scale
    double stretch;  // the filter's stretch: 1 when enlarging, 1/scale when shrinking
    double reach;    // the filter's half-width in source pixels
};

Axis axis(int frame_origin, int from, int to, ResampleFilter f) {
    Axis a{frame_origin, from, to, double(to) / double(from), 1, 1};
    a.stretch = std::max(1.0, 1.0 / a.scale);
    a.reach = radius(f) * a.stretch;
    return a;
}

std::int64_t floor_div(std::int64_t n, std::int64_t d) { return n / d - ((n % d != 0) && ((n < 0) != (d < 0))); }

// The destination pixels [first, last) that the source interval [s0, s1) covers once scaled,
// rounded outwards (in exact integer arithmetic): the data window scaled, as OpenImageIO's
// resize gives it. No ringing halo grows past it, and a sprite smaller than a destination
// pixel still gets one.
std::pair<std::int64_t, std::int64_t> reached(const Axis& a, int s0, int s1) {
    return {floor_div((std::int64_t(s0) - a.origin) * a.to, a.from),
            -floor_div(-(std::int64_t(s1) - a.origin) * a.to, a.from)};
}

// The weights of one destination pixel over source pixels [first, first + weights.size()).
struct Taps {
    int first = 0;
    std::vector<float> weights;
};

// Normalized over the taps inside the source's data [s0, s1) (as OpenImageIO does): the edge
// of a full-frame plate keeps its brightness instead of fading into the zeros beyond it, and a
// constant stays constant. Within a layer's transparent border the zeros are data and count.
Taps taps(const Axis& a, ResampleFilter f, int x, int s0, int s1) {
    const double u = a.origin + (x + 0.5) / a.scale;  // the centre, in source coordinates
    Taps t;
    t.first = std::max(int(std::floor(u - a.reach)), s0);
    const int last = std::min(int(std::ceil(u + a.reach)), s1 - 1);
    double total = 0;
    std::vector<double> w;
    for (int i = t.first; i <= last; ++i) {
        w.push_back(weight(f, (i + 0.5 - u) / a.stretch));
        total += w.back();
    }
    for (double v : w) t.weights.push_back(float(total > 0 ? v / total : 0));
    return t;
}

std::vector<Taps> axis_taps(const Axis& a, ResampleFilter f, int d0, int d1, int s0, int s1) {
    std::vector<Taps> out(std::size_t(std::max(0, d1 - d0)));
    for (int x = d0; x < d1; ++x) out[std::size_t(x - d0)] = taps(a, f, x, s0, s1);
    return out;
}

int to_int(std::int64_t v, const char* what) {
    if (v < INT_MIN || v > INT_MAX) throw Error(std::string("resample: the scaled ") + what + " leaves the 32-bit range of a box");
    return int(v);
}

}  // namespace

Box resample_extent(const Box& extent, const Box& frame, int width, int height, ResampleFilter filter) {
    if (extent.empty() || frame.empty()) return {};
    const Axis ax = axis(frame.x0, frame.width(), width, filter), ay = axis(frame.y0, frame.height(), height, filter);
    auto [x0, x1] = reached(ax, extent.x0, extent.x1);
    auto [y0, y1] = reached(ay, extent.y0, extent.y1);
    return Box{to_int(x0, "data window"), to_int(y0, "data window"), to_int(x1, "data window"),
               to_int(y1, "data window")};
}

Image resample_image(const Image& src, int width, int height, ResampleFilter filter) {
    const Box& frame = src.display();
    const Box& s = src.data();
    const Box e = resample_extent(s, frame, width, height, filter);
    Image out(Box{0, 0, width, height}, e, Init::Zero);
    if (e.empty()) return out;
    const Axis ax = axis(frame.x0, frame.width(), width, filter), ay = axis(frame.y0, frame.height(), height, filter);
    const std::vector<Taps> hx = axis_taps(ax, filter, e.x0, e.x1, s.x0, s.x1);
    const std::vector<Taps> vy = axis_taps(ay, filter, e.y0, e.y1, s.y0, s.y1);
    // Horizontal pass: every source row, at the destination's columns.
    Image rows(frame, Box{e.x0, s.y0, e.x1, s.y1}, Init::Uninitialized);
    tbb::parallel_for(s.y0, s.y1, [&](int y) {
        float* o = rows.row(y);
        for (int x = e.x0; x < e.x1; ++x, o += 4) {
            const Taps& t = hx[std::size_t(x - e.x0)];
            float acc[4] = {0, 0, 0, 0};
            const float* p = t.weights.empty() ? nullptr : src.pixel(t.first, y);
            for (float w : t.weights)
                for (int c = 0; c < 4; ++c) acc[c] += w * *p++;
            for (int c = 0; c < 4; ++c) o[c] = acc[c];
        }
    });
    // Vertical pass: each destination row from the rows its taps name.
    tbb::parallel_for(e.y0, e.y1, [&](int y) {
        const Taps& t = vy[std::size_t(y - e.y0)];
        float* o = out.row(y);
        const std::size_t n = std::size_t(e.width()) * 4;
        for (std::size_t k = 0; k < t.weights.size(); ++k) {
            const float* r = rows.row(t.first + int(k));
            const float w = t.weights[k];
            for (std::size_t i = 0; i < n; ++i) o[i] += w * r[i];
        }
    });
    return out;
}

}  // namespace comp::detail

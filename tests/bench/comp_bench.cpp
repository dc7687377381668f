// comp_bench — speed next to error (issue 5). One program, one table.
//
//     comp_bench [--quick] [--reps N] [--work DIR] [--comp PATH] [--comp-before PATH]
//                [--results FILE] [--plot-data FILE] [--only LIST]   (LIST: mem, e2e, over2,
//                chain8, image2, sprites, dissolve, longchain, or an end-to-end row's name)
//
// --comp-before names another comp build (the code before a change): the EXR chain rows
// then time it beside comp and the peers, so "faster than before" is a same-run ratio.
//
// Every workload is timed together with what it is compared against, interleaved rep by
// rep (comp, peer, bound, comp, peer, bound, ...), so that a neighbour's compile hurts
// both sides of a ratio alike; ratios are the median of the per-rep ratios, never a ratio
// of medians measured at different moments. The bandwidth bound is measured in the same
// loop: a plain multi-threaded streaming read of the same input bytes and write of the
// same output bytes, so "% of bound" says how close comp comes to what the memory allows.
//
// Errors are against a float64 reference computed here, in double, from the very float
// (or 8-bit) values the tools were given, with the operators written out again from the
// paper (not by calling libcomp), so a wrong kernel cannot agree with itself.
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/combinable.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/graph.h"
#include "comp/image.h"
#include "comp/io.h"

namespace fs = std::filesystem;
using comp::BinaryOp;
using comp::Init;
using comp::Box;
using comp::Image;
using comp::UnaryOp;

extern char** environ;

namespace {

// ---- settings --------------------------------------------------------------------------

struct Settings {
    bool quick = false;
    int reps = 5;       // in-memory reps
    int e2e_reps = 3;   // end-to-end reps (peers take seconds per run)
    int threads = 2;
    int width = 3840, height = 2160;
    int seq_width = 1920, seq_height = 1080, frames = 48;
    int chain_layers = 10000, chain_size = 64;
    int sprite_count = 64, sprite_size = 256;
    std::string work, comp_exe, comp_before, results, plot_data, only;
};
Settings S;

double now_s() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Runs each function once per rep, interleaved, and returns every function's times.
std::vector<std::vector<double>> measure(int reps, const std::vector<std::function<void()>>& fns) {
    std::vector<std::vector<double>> t(fns.size());
    for (int r = 0; r < reps; ++r)
        for (std::size_t i = 0; i < fns.size(); ++i) {
            const double t0 = now_s();
            fns[i]();
            t[i].push_back(now_s() - t0);
        }
    return t;
}

// The per-rep ratio a/b, then its median: the pairwise ratio.
double pair_ratio(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> r;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) r.push_back(a[i] / b[i]);
    return median(r);
}

// Runs fn inside an arena of n threads (what EvalOptions::threads does for comp).
template <typename F>
void with_threads(int n, F&& fn) {
    tbb::task_arena arena(n);
    arena.execute(fn);
}

// ---- the float64 reference: the operators once more, in double ------------------------

using D4 = std::array<double, 4>;
double clamp01(double a) { return a < 0 ? 0 : (a > 1 ? 1 : a); }
D4 ref_over(const D4& a, const D4& b) {  // A + (1 - aA) B
    const double f = 1 - clamp01(a[3]);
    return {a[0] + f * b[0], a[1] + f * b[1], a[2] + f * b[2], a[3] + f * b[3]};
}
D4 ref_out(const D4& a, const D4& b) {  // A held out by B: (1 - aB) A
    const double f = 1 - clamp01(b[3]);
    return {f * a[0], f * a[1], f * a[2], f * a[3]};
}
D4 ref_plus(const D4& a, const D4& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]}; }
D4 ref_darken(const D4& a, double p) { return {p * a[0], p * a[1], p * a[2], a[3]}; }
D4 ref_dissolve(const D4& a, double s) { return {s * a[0], s * a[1], s * a[2], s * a[3]}; }

D4 at(const Image& im, int x, int y) {
    if (!im.data().contains(x, y)) return {0, 0, 0, 0};
    const float* p = im.pixel(x, y);
    return {p[0], p[1], p[2], p[3]};
}

struct Err {
    double max_abs = 0, mean_abs = 0, max_ulp = 0;
    double rounded_pct = NAN, within1_pct = NAN;  // 8-bit outputs only
    double worst_miss = NAN;  // of the wrongly rounded bytes, the largest |exact*255 - nearest half|
    bool valid = false;
};

// One float32 ulp at v: the spacing of floats around the rounded reference.
double ulp_at(double v) {
    const float f = std::fabs(float(v));
    const float up = std::nextafter(f, INFINITY);
    return double(up) - double(f);
}

// Compares a float image (any data window; zero outside it) with the reference over the
// whole display window.
template <typename Ref>
Err compare(const Image& got, const Box& frame, Ref&& ref) {
    struct Acc {
        double max_abs = 0, sum = 0, max_ulp = 0;
        std::int64_t n = 0;
    };
    tbb::combinable<Acc> acc;
    tbb::parallel_for(tbb::blocked_range<int>(frame.y0, frame.y1), [&](const tbb::blocked_range<int>& r) {
        Acc& a = acc.local();
        for (int y = r.begin(); y != r.end(); ++y)
            for (int x = frame.x0; x < frame.x1; ++x) {
                const D4 g = at(got, x, y), e = ref(x, y);
                for (int k = 0; k < 4; ++k) {
                    const double d = std::fabs(g[k] - e[k]);
                    a.max_abs = std::max(a.max_abs, d);
                    a.sum += d;
                    a.max_ulp = std::max(a.max_ulp, d / ulp_at(e[k]));
                    ++a.n;
                }
            }
    });
    Acc total;
    acc.combine_each([&](const Acc& a) {
        total.max_abs = std::max(total.max_abs, a.max_abs);
        total.max_ulp = std::max(total.max_ulp, a.max_ulp);
        total.sum += a.sum;
        total.n += a.n;
    });
    Err e;
    e.max_abs = total.max_abs;
    e.mean_abs = total.n ? total.sum / double(total.n) : 0;
    e.max_ulp = total.max_ulp;
    e.valid = true;
    return e;
}

// ---- the bandwidth bound -------------------------------------------------------------

// out = sum of the inputs, span by span through a small buffer: each input byte read once,
// each output byte written once, with the same 2 threads. The arithmetic is trivial, so
// this is what the memory system allows for the workload's bytes.
__attribute__((target_clones("avx512f", "avx2", "default"))) void add_into(float* acc, const float* p, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) acc[i] += p[i];
}
void stream_bound(const std::vector<const float*>& in, float* out, std::size_t floats, int threads) {
    constexpr std::size_t chunk = 4096;
    with_threads(threads, [&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (floats + chunk - 1) / chunk, 64),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              alignas(64) float acc[chunk];
                              for (std::size_t c = r.begin(); c != r.end(); ++c) {
                                  const std::size_t i0 = c * chunk, n = std::min(chunk, floats - i0);
                                  std::memcpy(acc, in[0] + i0, n * sizeof(float));
                                  for (std::size_t k = 1; k < in.size(); ++k) add_into(acc, in[k] + i0, n);
                                  std::memcpy(out + i0, acc, n * sizeof(float));
                              }
                          });
    });
}

// A multi-threaded memcpy (the sprites' yardstick: copying the plate once).
void parallel_copy(const float* from, float* to, std::size_t floats, int threads) {
    constexpr std::size_t chunk = 1 << 16;
    with_threads(threads, [&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (floats + chunk - 1) / chunk),
                          [&](const tbb::blocked_range<std::size_t>& r) {
                              for (std::size_t c = r.begin(); c != r.end(); ++c) {
                                  const std::size_t i0 = c * chunk, n = std::min(chunk, floats - i0);
                                  std::memcpy(to + i0, from + i0, n * sizeof(float));
                              }
                          });
    });
}


// ---- generated inputs -------------------------------------------------------------------

std::uint32_t hash(std::uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}
double hash01(std::uint32_t a, std::uint32_t b, std::uint32_t c = 0) {
    return double(hash(a * 0x9e3779b1U ^ hash(b + 0x632be5abU * c))) / 4294967296.0;
}
float clampf(double v, double lo, double hi) { return float(std::min(hi, std::max(lo, v))); }

template <typename F>
void fill(Image& im, F&& f) {  // f(x, y, float* rgba) over the data window
    const Box d = im.data();
    tbb::parallel_for(tbb::blocked_range<int>(d.y0, d.y1), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y != r.end(); ++y) {
            float* p = im.row(y);
            for (int x = d.x0; x < d.x1; ++x, p += 4) f(x, y, p);
        }
    });
}

// A layer of a generic chain: smooth alpha fields that are 0 in places, 1 in others and
// fractional between, with colour gradients (premultiplied, colour <= alpha).
Image chain_layer(int w, int h, int k) {
    Image im(w, h, Init::Uninitialized);
    const double fx = (2 + 3 * hash01(k, 1)) * 2 * M_PI / w, fy = (2 + 3 * hash01(k, 2)) * 2 * M_PI / h;
    const double px = 6.28 * hash01(k, 3), py = 6.28 * hash01(k, 4);
    const double r0 = hash01(k, 5), g0 = hash01(k, 6), b0 = hash01(k, 7);
    fill(im, [&](int x, int y, float* p) {
        const double a = clampf(0.45 + 0.9 * std::sin(fx * x + px) * std::cos(fy * y + py) +
                                    0.05 * (hash01(x, y, k) - 0.5), 0, 1);
        const double u = double(x) / w, v = double(y) / h;
        p[0] = float(a * (0.5 * r0 + 0.5 * u));
        p[1] = float(a * (0.5 * g0 + 0.5 * v));
        p[2] = float(a * (0.5 * b0 + 0.5 * (1 - u)));
        p[3] = float(a);
    });
    return im;
}

// Porter & Duff's Image2 layers.
struct Image2Layers {
    Image stars, planet, bfire, ffire;
};
Image2Layers image2_layers(int w, int h) {
    Image2Layers L;
    const Box frame{0, 0, w, h};
    const double cx = 0.45 * w, cy = 0.5 * h, rad = 0.3 * h;
    L.stars = Image(w, h, Init::Uninitialized);
    fill(L.stars, [&](int x, int y, float* p) {  // opaque black sky, ~0.2 % stars
        const double s = hash01(x, y, 101);
        const float v = s < 0.002 ? float(0.2 + 400 * s) : 0.f;
        p[0] = v, p[1] = v, p[2] = 0.9f * v, p[3] = 1.f;
    });
    auto box_around = [&](double x, double y, double rx, double ry) {
        return comp::intersect(frame, Box{int(x - rx), int(y - ry), int(std::ceil(x + rx)), int(std::ceil(y + ry))});
    };
    L.planet = Image(frame, box_around(cx, cy, rad + 2, rad + 2), Init::Zero);
    fill(L.planet, [&](int x, int y, float* p) {  // a shaded, banded disc with an antialiased edge
        const double dx = x + 0.5 - cx, dy = y + 0.5 - cy, d = std::sqrt(dx * dx + dy * dy);
        const double a = clampf(rad - d + 0.5, 0, 1);
        const double nz = std::sqrt(std::max(0.0, 1 - (d / rad) * (d / rad)));
        const double lit = std::max(0.05, 0.6 * nz - 0.5 * dx / rad * 0.6 - 0.3 * dy / rad * 0.6 + 0.2);
        const double band = 0.75 + 0.25 * std::sin(dy / rad * 9);
        p[0] = float(a * lit * 0.55 * band), p[1] = float(a * lit * 0.6 * band), p[2] = float(a * lit * 0.9);
        p[3] = float(a);
    });
    // Fire blobs: gaussian bumps near the planet's limb.
    auto blobs = [&](double x, double y, int seed, int count) {
        double f = 0;
        for (int i = 0; i < count; ++i) {
            const double ang = 6.28 * hash01(i, seed), rr = rad * (0.9 + 0.4 * hash01(i, seed, 1));
            const double bx = cx + rr * std::cos(ang), by = cy + rr * std::sin(ang);
            const double s = rad * (0.08 + 0.1 * hash01(i, seed, 2));
            const double q = ((x - bx) * (x - bx) + (y - by) * (y - by)) / (s * s);
            if (q < 16) f += std::exp(-q);
        }
        return std::min(f, 1.5);
    };
    L.bfire = Image(frame, box_around(cx, cy, 1.6 * rad, 1.6 * rad), Init::Zero);
    fill(L.bfire, [&](int x, int y, float* p) {  // fire behind the planet, partly opaque
        const double f = blobs(x, y, 7, 24);
        const double a = clampf(0.6 * f, 0, 1);
        p[0] = float(1.2 * f * 0.6), p[1] = float(0.5 * f * 0.6), p[2] = float(0.1 * f * 0.6), p[3] = float(a);
    });
    L.ffire = Image(frame, box_around(cx, cy + 0.6 * rad, 1.2 * rad, 0.8 * rad), Init::Zero);
    fill(L.ffire, [&](int x, int y, float* p) {  // emissive fire in front: alpha ~0, colour > 0
        const double f = blobs(x, y, 13, 16);
        p[0] = float(f), p[1] = float(0.6 * f), p[2] = float(0.2 * f), p[3] = float(0.02 * f);
    });
    return L;
}

// ---- the report ----------------------------------------------------------------------

struct Row {
    std::string workload, run;
    double median_s = NAN;
    double ratio = NAN;       // this run's time / the workload's comp time, pairwise
    double bound_s = NAN;     // the bandwidth bound of the same bytes, same run
    double rss_mb = NAN;      // peak resident set (commands only)
    Err err;
    double mpix = 0;          // megapixel-operations per run: output pixels x binary ops (plot)
    std::string tag;          // the plot's label; empty: not plotted
    // Operators on the DAG's longest path: float32 may be off by 1.5 ulps per operator
    // (three roundings of at most half an ulp each: 1 - alpha, the product, the sum), so
    // "within float32 rounding" means max ulps <= 1.5 * depth; Float64 mode rounds once
    // (<= 0.5 ulp). 0: no such claim (half and 8-bit outputs).
    int depth = 0;
    bool wide = false;
    std::string note;
};
std::vector<Row> rows;

std::string num(const char* f, double v) {  // printf one number, "—" if not finite
    if (!std::isfinite(v)) return "—";
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}
std::string fmt_err(double v) {
    if (!std::isfinite(v)) return "—";
    if (v == 0) return "0";
    return num("%.2e", v);
}

void print_row(const Row& r) {
    std::fprintf(stderr, "  %-28s %-36s %10s ms  ratio %s  bound %s  err %s\n", r.workload.c_str(), r.run.c_str(),
                 num("%.1f", r.median_s * 1e3).c_str(), num("%.2f", r.ratio).c_str(),
                 num("%.1f", r.bound_s * 1e3).c_str(), fmt_err(r.err.max_abs).c_str());
}
void add(Row r) {
    print_row(r);
    rows.push_back(std::move(r));
}

std::string rounding_verdict(const Row& r) {
    if (r.depth <= 0) return "";
    const double limit = r.wide ? 0.5 : 1.5 * r.depth;
    return " (≤ " + num("%.1f", limit) + (r.err.max_ulp <= limit * (1 + 1e-9) ? " ✓)" : " ✗)");
}

std::string table() {
    std::ostringstream s;
    s << "| workload | run | median ms | ratio to comp (pairwise) | bound ms (same run) | % of bound | peak RSS MB "
         "| max err | mean err | max err, f32 ulps | 8-bit correctly rounded |\n";
    s << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Row& r : rows) {
        const double frac = r.bound_s / r.median_s * 100;
        s << "| " << r.workload << " | " << r.run << (r.note.empty() ? "" : " (" + r.note + ")") << " | "
          << num(r.median_s < 0.01 ? "%.2f" : "%.1f", r.median_s * 1e3) << " | " << num("%.2f×", r.ratio) << " | "
          << num("%.1f", r.bound_s * 1e3) << " | " << num("%.0f %%", frac) << " | " << num("%.0f", r.rss_mb) << " | "
          << (r.err.valid ? fmt_err(r.err.max_abs) : "—") << " | " << (r.err.valid ? fmt_err(r.err.mean_abs) : "—")
          << " | " << (r.err.valid && std::isnan(r.err.rounded_pct) ? num("%.2f", r.err.max_ulp) + rounding_verdict(r) : "—")
          << " | "
          << (std::isfinite(r.err.rounded_pct)
                  ? num("%.4f %%", r.err.rounded_pct) + " (±1: " + num("%.2f %%", r.err.within1_pct) + ")" +
                        (std::isfinite(r.err.worst_miss)
                             ? "; misses ≤ " + num("%.1e", r.err.worst_miss) + " from a tie"
                             : "")
                  : "—")
          << " |\n";
    }
    return s.str();
}

// ---- in-memory workloads ----------------------------------------------------------------

comp::EvalOptions eval_opts(int threads, comp::Precision p = comp::Precision::Float32) {
    comp::EvalOptions o;
    o.threads = threads;
    o.precision = p;
    return o;
}

// L1 over (L2 over (... over Ln)) as a Graph.
comp::NodeId over_chain(comp::Graph& g, const std::vector<Image>& L) {
    comp::NodeId acc = g.input(L.back(), "L" + std::to_string(L.size()));
    for (int k = int(L.size()) - 2; k >= 0; --k) acc = g.binary(BinaryOp::Over, g.input(L[std::size_t(k)], "L" + std::to_string(k + 1)), acc);
    return acc;
}
Image eager_chain(const std::vector<Image>& L, int threads) {
    Image acc = comp::composite(BinaryOp::Over, L[L.size() - 2], L.back(), eval_opts(threads));
    for (int k = int(L.size()) - 3; k >= 0; --k) acc = comp::composite(BinaryOp::Over, L[std::size_t(k)], acc, eval_opts(threads));
    return acc;
}
D4 ref_chain(const std::vector<Image>& L, int x, int y) {
    D4 acc = at(L.back(), x, y);
    for (int k = int(L.size()) - 2; k >= 0; --k) acc = ref_over(at(L[std::size_t(k)], x, y), acc);
    return acc;
}

// OpenImageIO's ImageBufAlgo as an in-memory peer: the images wrapped, not copied.
OIIO::ImageBuf wrap(const Image& im) {
    OIIO::ImageSpec spec(im.data().width(), im.data().height(), 4, OIIO::TypeDesc::FLOAT);
    spec.x = im.data().x0, spec.y = im.data().y0;
    spec.full_x = im.display().x0, spec.full_y = im.display().y0;
    spec.full_width = im.display().width(), spec.full_height = im.display().height();
    spec.alpha_channel = 3;
    return OIIO::ImageBuf(spec, const_cast<float*>(im.pixels()));
}
Image unwrap(const OIIO::ImageBuf& b) {
    const OIIO::ImageSpec& s = b.spec();
    Image im(Box{s.full_x, s.full_y, s.full_x + s.full_width, s.full_y + s.full_height},
             Box{s.x, s.y, s.x + s.width, s.y + s.height}, Init::Uninitialized);
    b.get_pixels(b.roi(), OIIO::TypeDesc::FLOAT, im.pixels());
    return im;
}

void bench_chain(const std::vector<Image>& L, const std::string& workload) {
    const int w = L[0].data().width(), h = L[0].data().height();
    const Box frame = L[0].display();
    comp::Graph g;
    const comp::NodeId root = over_chain(g, L);
    Image out(frame, g.extent(root), Init::Zero), out1(frame, g.extent(root), Init::Zero),
        out64(frame, g.extent(root), Init::Zero), bound_out(w, h, Init::Zero);
    Image eager, oiio;
    std::vector<const float*> ins;
    for (const Image& im : L) ins.push_back(im.pixels());
    const std::size_t floats = std::size_t(w) * h * 4;
    std::vector<OIIO::ImageBuf> wrapped;
    for (const Image& im : L) wrapped.push_back(wrap(im));
    auto t = measure(S.reps, {
        [&] { g.evaluate_into(root, out, eval_opts(S.threads)); },
        [&] { g.evaluate_into(root, out1, eval_opts(1)); },
        [&] { g.evaluate_into(root, out64, eval_opts(S.threads, comp::Precision::Float64)); },
        [&] { eager = eager_chain(L, S.threads); },
        [&] {
            OIIO::ImageBuf acc = OIIO::ImageBufAlgo::over(wrapped[L.size() - 2], wrapped.back(), {}, S.threads);
            for (int k = int(L.size()) - 3; k >= 0; --k)
                acc = OIIO::ImageBufAlgo::over(wrapped[std::size_t(k)], acc, {}, S.threads);
            oiio = unwrap(acc);
        },
        [&] { stream_bound(ins, bound_out.pixels(), floats, S.threads); },
        [&] { stream_bound(ins, bound_out.pixels(), floats, 1); },
    });
    const double bound = median(t[5]);
    auto ref = [&](int x, int y) { return ref_chain(L, x, y); };
    const double mpix = double(w) * h / 1e6;
    auto row = [&](std::string run, int i, const Image& im, std::string tag, std::string note = {}) {
        Row r;
        r.workload = workload;
        r.run = std::move(run);
        r.median_s = median(t[std::size_t(i)]);
        r.ratio = pair_ratio(t[std::size_t(i)], t[0]);
        r.bound_s = bound;
        r.err = compare(im, frame, ref), r.depth = int(L.size()) - 1, r.wide = i == 2;
        r.mpix = mpix * double(L.size() - 1);
        r.tag = std::move(tag);
        r.note = std::move(note);
        add(r);
    };
    const std::string th = std::to_string(S.threads) + " threads";
    row("comp fused Graph, float32, " + th, 0, out, "comp fused f32");
    row("comp fused Graph, float32, 1 thread", 1, out1, "comp fused f32, 1 thread",
        "scaling 1→" + std::to_string(S.threads) + ": " + num("%.2f×", pair_ratio(t[1], t[0])) +
            "; the bound itself scales " + num("%.2f×", pair_ratio(t[6], t[5])));
    row("comp fused Graph, Float64 mode, " + th, 2, out64, "comp fused Float64");
    row("comp eager (one op at a time), " + th, 3, eager, "comp eager");
    row("OIIO ImageBufAlgo::over chain, " + th, 4, oiio, "OIIO IBA::over");
}

void bench_over2(const std::vector<Image>& L) {
    std::vector<Image> two;
    two.push_back(Image(L[0]));
    two.push_back(Image(L[1]));
    const int w = L[0].data().width(), h = L[0].data().height();
    const Box frame = L[0].display();
    comp::Graph g;
    const comp::NodeId root = g.binary(BinaryOp::Over, g.input(two[0], "A"), g.input(two[1], "B"));
    Image out(frame, g.extent(root), Init::Zero), out1(frame, g.extent(root), Init::Zero), bound_out(w, h, Init::Zero),
        eager, oiio;
    OIIO::ImageBuf A = wrap(two[0]), B = wrap(two[1]);
    const std::size_t floats = std::size_t(w) * h * 4;
    auto t = measure(S.reps, {
        [&] { g.evaluate_into(root, out, eval_opts(S.threads)); },
        [&] { g.evaluate_into(root, out1, eval_opts(1)); },
        [&] { eager = comp::composite(BinaryOp::Over, two[0], two[1], eval_opts(S.threads)); },
        [&] { oiio = unwrap(OIIO::ImageBufAlgo::over(A, B, {}, S.threads)); },
        [&] { stream_bound({two[0].pixels(), two[1].pixels()}, bound_out.pixels(), floats, S.threads); },
    });
    auto ref = [&](int x, int y) { return ref_over(at(two[0], x, y), at(two[1], x, y)); };
    const double bound = median(t[4]);
    auto row = [&](std::string run, int i, const Image& im, std::string note = {}) {
        Row r;
        r.workload = "A over B";
        r.run = std::move(run);
        r.median_s = median(t[std::size_t(i)]);
        r.ratio = pair_ratio(t[std::size_t(i)], t[0]);
        r.bound_s = bound;
        r.err = compare(im, frame, ref), r.depth = 1;
        r.mpix = double(w) * h / 1e6;
        r.note = std::move(note);
        add(r);
    };
    row("comp Graph into a touched buffer, " + std::to_string(S.threads) + " threads", 0, out);
    row("comp Graph, 1 thread", 1, out1, "scaling: " + num("%.2f×", pair_ratio(t[1], t[0])));
    row("comp::over (new image: page faults)", 2, eager);
    row("OIIO ImageBufAlgo::over (new image)", 3, oiio);
}

void bench_image2() {
    Image2Layers L = image2_layers(S.width, S.height);
    const Box frame = L.stars.display();
    comp::Graph g;
    const auto ff = g.input(L.ffire, "FFire"), bf = g.input(L.bfire, "BFire"), pl = g.input(L.planet, "Planet"),
               st = g.input(L.stars, "Stars");
    const auto root = g.binary(BinaryOp::Over, g.binary(BinaryOp::Plus, ff, g.binary(BinaryOp::Out, bf, pl)),
                               g.binary(BinaryOp::Over, g.unary(UnaryOp::Darken, pl, 0.8f), st));
    Image out(frame, g.extent(root), Init::Zero), out64(frame, g.extent(root), Init::Zero), eager;
    // The bound: one read of each input's data window, one write of the frame.
    Image bound_out(frame, frame, Init::Zero);
    const std::size_t floats = bound_out.pixel_count() * 4;
    std::vector<Image> padded;  // the inputs' bytes as flat streams of the same total size
    std::size_t in_floats = (L.stars.pixel_count() + L.planet.pixel_count() + L.bfire.pixel_count() +
                             L.ffire.pixel_count()) * 4;
    std::vector<float> flat_in(in_floats, 1.f);
    std::vector<float> flat_out(floats);
    // Reading in_floats and writing floats: summing the inputs as one stream into a buffer of
    // in_floats would write too much, so stream the inputs' bytes into a small sink and
    // write the frame separately, both in the same timing.
    auto bound = [&] {
        const std::size_t parts = (in_floats + floats - 1) / floats;
        std::vector<const float*> ins;
        for (std::size_t k = 0; k < parts; ++k) ins.push_back(flat_in.data() + std::min(k * floats, in_floats - floats));
        stream_bound(ins, flat_out.data(), floats, S.threads);
    };
    auto t = measure(S.reps, {
        [&] { g.evaluate_into(root, out, eval_opts(S.threads)); },
        [&] { g.evaluate_into(root, out64, eval_opts(S.threads, comp::Precision::Float64)); },
        [&] {
            eager = comp::over(comp::plus(L.ffire, comp::out(L.bfire, L.planet)),
                               comp::over(comp::darken(L.planet, 0.8f), L.stars));
        },
        bound,
    });
    auto ref = [&](int x, int y) {
        const D4 P = at(L.planet, x, y);
        return ref_over(ref_plus(at(L.ffire, x, y), ref_out(at(L.bfire, x, y), P)),
                        ref_over(ref_darken(P, double(0.8f)), at(L.stars, x, y)));
    };
    const double b = median(t[3]);
    const char* names[] = {"comp fused Graph, float32", "comp fused Graph, Float64 mode", "comp eager (6 calls)"};
    const Image* ims[] = {&out, &out64, &eager};
    for (int i = 0; i < 3; ++i) {
        Row r;
        r.workload = "Image2 (Porter-Duff)";
        r.run = names[i];
        r.median_s = median(t[std::size_t(i)]);
        r.ratio = pair_ratio(t[std::size_t(i)], t[0]);
        r.bound_s = b;
        r.err = compare(*ims[i], frame, ref), r.depth = 3, r.wide = i == 1;
        r.mpix = double(frame.area()) / 1e6;
        add(r);
    }
}

void bench_sprites() {
    const int w = S.width, h = S.height, n = S.sprite_count, sz = S.sprite_size;
    const Box frame{0, 0, w, h};
    Image plate = chain_layer(w, h, 77);
    fill(plate, [](int, int, float* p) { p[3] = 1.f; });  // an opaque plate
    std::vector<Image> sprites;
    for (int i = 0; i < n; ++i) {
        const int x0 = int(hash01(i, 31) * (w - sz)), y0 = int(hash01(i, 32) * (h - sz));
        Image s(frame, Box{x0, y0, x0 + sz, y0 + sz}, Init::Zero);
        const double cr = hash01(i, 33), cg = hash01(i, 34), cb = hash01(i, 35);
        fill(s, [&](int x, int y, float* p) {  // a soft disc
            const double dx = x - x0 - sz / 2.0 + 0.5, dy = y - y0 - sz / 2.0 + 0.5;
            const double a = clampf((sz / 2.0 - std::sqrt(dx * dx + dy * dy)) / 8, 0, 1) * 0.9;
            p[0] = float(a * cr), p[1] = float(a * cg), p[2] = float(a * cb), p[3] = float(a);
        });
        sprites.push_back(std::move(s));
    }
    comp::Graph g;
    comp::NodeId acc = g.input(plate, "plate");
    for (int i = n - 1; i >= 0; --i) acc = g.binary(BinaryOp::Over, g.input(sprites[std::size_t(i)]), acc);
    Image out(frame, g.extent(acc), Init::Zero), copy(w, h, Init::Zero), eager;
    const std::size_t floats = plate.pixel_count() * 4;
    auto t = measure(S.reps, {
        [&] { g.evaluate_into(acc, out, eval_opts(S.threads)); },
        [&] { parallel_copy(plate.pixels(), copy.pixels(), floats, S.threads); },
        [&] {
            eager = plate;
            for (int i = n - 1; i >= 0; --i) eager = comp::composite(BinaryOp::Over, sprites[std::size_t(i)], eager, eval_opts(S.threads));
        },
    });
    auto ref = [&](int x, int y) {
        D4 a = at(plate, x, y);
        for (int i = n - 1; i >= 0; --i)
            if (sprites[std::size_t(i)].data().contains(x, y)) a = ref_over(at(sprites[std::size_t(i)], x, y), a);
        return a;
    };
    const double b = median(t[1]);
    const std::string wl = std::to_string(n) + " sprites " + std::to_string(sz) + "² over plate";
    Row r;
    r.workload = wl;
    r.run = "comp fused Graph";
    r.median_s = median(t[0]);
    r.ratio = 1;
    r.bound_s = b;
    r.err = compare(out, frame, ref), r.depth = n;
    r.mpix = double(frame.area()) / 1e6;
    r.note = "bound = memcpy of the plate; " + num("%.2f×", pair_ratio(t[0], t[1])) + " of it";
    add(r);
    Row e = r;
    e.run = "comp eager (64 calls)";
    e.median_s = median(t[2]);
    e.ratio = pair_ratio(t[2], t[0]);
    e.err = compare(eager, frame, ref);
    e.note = num("%.2f×", pair_ratio(t[2], t[1])) + " of the memcpy";
    add(e);
}

void bench_dissolve() {
    const int w = S.seq_width, h = S.seq_height, F = S.frames;
    Image Sx = chain_layer(w, h, 201), Dx = chain_layer(w, h, 202);
    const Box frame = Sx.display();
    Image out(w, h, Init::Zero), out64(w, h, Init::Zero), bound_out(w, h, Init::Zero), eager;
    auto tval = [&](int f) { return F > 1 ? float(f - 1) / float(F - 1) : 0.f; };
    // Errors are gathered over every frame (the worst frame's max, the mean of means).
    Err e32, e64, eeg;
    auto fold = [&](Err& into, const Err& e) {
        into.valid = true;
        into.max_abs = std::max(into.max_abs, e.max_abs);
        into.max_ulp = std::max(into.max_ulp, e.max_ulp);
        into.mean_abs += e.mean_abs / F;
    };
    auto frame_graph = [&](comp::Graph& g, int f) {
        const float t = tval(f);
        return g.binary(BinaryOp::Plus, g.unary(UnaryOp::Dissolve, g.input(Sx, "S"), t),
                        g.unary(UnaryOp::Dissolve, g.input(Dx, "D"), 1.f - t));
    };
    auto check = [&](int f, Err& into, const Image& im) {
        const double t = tval(f), u = double(1.f - tval(f));
        fold(into, compare(im, frame, [&](int x, int y) {
                 return ref_plus(ref_dissolve(at(Sx, x, y), t), ref_dissolve(at(Dx, x, y), u));
             }));
    };
    const std::size_t floats = std::size_t(w) * h * 4;
    bool checking = false;
    std::vector<std::function<void()>> fns = {
        [&] {
            for (int f = 1; f <= F; ++f) {
                comp::Graph g;
                g.evaluate_into(frame_graph(g, f), out, eval_opts(S.threads));
                if (checking) check(f, e32, out);
            }
        },
        [&] {
            for (int f = 1; f <= F; ++f) {
                comp::Graph g;
                g.evaluate_into(frame_graph(g, f), out64, eval_opts(S.threads, comp::Precision::Float64));
                if (checking) check(f, e64, out64);
            }
        },
        [&] {
            for (int f = 1; f <= F; ++f) {
                eager = comp::plus(comp::dissolve(Sx, tval(f)), comp::dissolve(Dx, 1.f - tval(f)));
                if (checking) check(f, eeg, eager);
            }
        },
        [&] {
            for (int f = 1; f <= F; ++f) stream_bound({Sx.pixels(), Dx.pixels()}, bound_out.pixels(), floats, S.threads);
        },
    };
    auto t = measure(S.reps, fns);
    checking = true;  // one more, untimed run of each that checks every frame
    for (int i = 0; i < 3; ++i) fns[std::size_t(i)]();
    const double b = median(t[3]);
    const char* names[] = {"comp fused Graph per frame", "comp fused Graph, Float64 mode", "comp eager (3 calls/frame)"};
    const Err* errs[] = {&e32, &e64, &eeg};
    for (int i = 0; i < 3; ++i) {
        Row r;
        r.workload = std::to_string(F) + "-frame dissolve " + std::to_string(w) + "×" + std::to_string(h);
        r.run = names[i];
        r.median_s = median(t[std::size_t(i)]);
        r.ratio = pair_ratio(t[std::size_t(i)], t[0]);
        r.bound_s = b;
        r.err = *errs[i], r.depth = 2, r.wide = i == 1;
        r.mpix = double(w) * h * F / 1e6;
        add(r);
    }
}

// Long chains: 10,000 layers of alpha 0.001. Back to front is L1 over (L2 over (...));
// front to back accumulates acc = acc over L_k, written as L_k under acc (dst-over).
void bench_long_chain() {
    const int n = S.chain_layers, sz = S.chain_size;
    constexpr int distinct = 16;  // layers cycle through 16 images (the Graph reads each once per span)
    std::vector<Image> L;
    for (int k = 0; k < distinct; ++k) {
        Image im(sz, sz, Init::Uninitialized);
        fill(im, [&](int x, int y, float* p) {
            const float a = 0.001f;
            p[0] = a * float(hash01(x, y, 3 * k)), p[1] = a * float(hash01(x, y, 3 * k + 1)),
            p[2] = a * float(hash01(x, y, 3 * k + 2)), p[3] = a;
        });
        L.push_back(std::move(im));
    }
    auto layer = [&](int k) -> const Image& { return L[std::size_t(k % distinct)]; };
    comp::Graph g;
    std::vector<comp::NodeId> in;
    for (int k = 0; k < distinct; ++k) in.push_back(g.input(L[std::size_t(k)]));
    comp::NodeId btf = in[std::size_t((n - 1) % distinct)];
    for (int k = n - 2; k >= 0; --k) btf = g.binary(BinaryOp::Over, in[std::size_t(k % distinct)], btf);
    comp::NodeId ftb = in[0];
    for (int k = 1; k < n; ++k) ftb = g.binary(BinaryOp::DstOver, in[std::size_t(k % distinct)], ftb);
    const Box frame = L[0].display();
    // The exact value, in double, back to front (the order does not matter in exact
    // arithmetic, and double's error here is ~1e-13).
    Image ref(sz, sz, Init::Zero);
    std::vector<D4> refd(std::size_t(sz) * sz);
    for (int y = 0; y < sz; ++y)
        for (int x = 0; x < sz; ++x) {
            D4 a = at(layer(n - 1), x, y);
            for (int k = n - 2; k >= 0; --k) a = ref_over(at(layer(k), x, y), a);
            refd[std::size_t(y) * sz + x] = a;
        }
    auto reff = [&](int x, int y) { return refd[std::size_t(y) * sz + x]; };
    struct Case {
        const char* name;
        comp::NodeId root;
        comp::Precision p;
    } cases[] = {{"back to front (over), float32", btf, comp::Precision::Float32},
                 {"front to back (under), float32", ftb, comp::Precision::Float32},
                 {"back to front (over), Float64 mode", btf, comp::Precision::Float64},
                 {"front to back (under), Float64 mode", ftb, comp::Precision::Float64}};
    std::vector<Image> outs;
    std::vector<std::function<void()>> fns;
    for (std::size_t i = 0; i < 4; ++i) outs.emplace_back(sz, sz, Init::Zero);
    for (std::size_t i = 0; i < 4; ++i)
        fns.push_back([&, i] { g.evaluate_into(cases[i].root, outs[i], eval_opts(S.threads, cases[i].p)); });
    auto t = measure(S.reps, fns);
    for (std::size_t i = 0; i < 4; ++i) {
        Row r;
        r.workload = std::to_string(n) + " layers α=0.001, " + std::to_string(sz) + "²";
        r.run = cases[i].name;
        r.median_s = median(t[i]);
        r.ratio = pair_ratio(t[i], t[0]);
        r.err = compare(outs[i], frame, reff), r.depth = n - 1, r.wide = i >= 2;
        r.mpix = double(sz) * sz * double(n - 1) / 1e6;
        r.tag = std::string("10k layers ") + (i % 2 ? "front-to-back " : "back-to-front ") + (i < 2 ? "f32" : "Float64");
        if (i >= 2) r.note = r.err.max_abs < 1e-6 ? "target < 1e-6 met" : "target < 1e-6 MISSED";
        add(r);
    }
}

// ---- end to end: commands on files in the page cache ------------------------------------

struct RunResult {
    double seconds = NAN, rss_mb = NAN;
    int status = -1;
};

// Runs argv under /usr/bin/time with stdout/stderr to a log, and takes the peak RSS from
// time's "%M" (its "Maximum resident set size"). Not wait4 here: a child spawned from this
// big process inherits this process's high-water RSS across exec, while time forks afresh.
RunResult run_command(const std::vector<std::string>& argv, const std::string& log) {
    const std::string rss_file = S.work + "/rss.txt";
    std::vector<std::string> full{"/usr/bin/time", "-f", "%M", "-o", rss_file};
    full.insert(full.end(), argv.begin(), argv.end());
    std::vector<char*> args;
    for (const auto& a : full) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    const double t0 = now_s();
    pid_t pid;
    RunResult r;
    if (posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ) != 0) {
        posix_spawn_file_actions_destroy(&fa);
        return r;
    }
    int status = 0;
    waitpid(pid, &status, 0);
    r.seconds = now_s() - t0;
    posix_spawn_file_actions_destroy(&fa);
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    std::ifstream f(rss_file);
    std::string line, last;
    while (std::getline(f, line))  // time writes "Command exited with non-zero status N" first on failure
        if (!line.empty()) last = line;
    try {
        r.rss_mb = std::stod(last) / 1024.0;
    } catch (const std::exception&) {
    }
    return r;
}

void write_exr(const Image& im, const std::string& path, const std::string& compression) {
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(im.data().width(), im.data().height(), 4, OIIO::TypeDesc::FLOAT);
    spec.alpha_channel = 3;
    spec.attribute("compression", compression);
    out->open(path, spec);
    out->write_image(OIIO::TypeDesc::FLOAT, im.pixels());
    out->close();
}

// vips's native format, made once with `vips rawload` (outside the timing) from raw floats.
// vips 8.14's composite takes alpha to run to 255 in every space but 16-bit (a 1-pixel test:
// 0.5-alpha A over B with alpha in [0,1] gives aB*(1 - 0.5/255)), so alpha is stored x255
// and colour stays premultiplied by the [0,1] alpha: the same algebra, in vips's units.
constexpr float vips_max_alpha = 255.f;
void write_vips(const Image& im, const std::string& path) {
    const std::string raw = path + ".raw";
    {
        std::vector<float> v(im.pixels(), im.pixels() + im.pixel_count() * 4);
        for (std::size_t i = 3; i < v.size(); i += 4) v[i] *= vips_max_alpha;
        std::ofstream f(raw, std::ios::binary);
        f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
    }
    run_command({"vips", "rawload", raw, path, std::to_string(im.data().width()), std::to_string(im.data().height()),
                 "4", "--format", "float", "--interpretation", "scrgb"},
                S.work + "/vips-convert.log");
    fs::remove(raw);
}

// A .v file: a 64-byte header, then band-interleaved pixels (float here).
Image read_vips(const std::string& path, const Box& frame) {
    std::ifstream f(path, std::ios::binary);
    std::int32_t hdr[16] = {};
    f.read(reinterpret_cast<char*>(hdr), 64);
    const int w = hdr[1], h = hdr[2], bands = hdr[3], fmt_code = hdr[5];
    if (!f || w != frame.width() || h != frame.height() || bands != 4 || fmt_code != 6) return Image();
    Image im(frame, frame, Init::Uninitialized);
    f.read(reinterpret_cast<char*>(im.pixels()), std::streamsize(im.pixel_count() * 16));
    if (!f) return Image();
    for (std::size_t i = 0; i < im.pixel_count(); ++i) im.pixels()[i * 4 + 3] /= vips_max_alpha;
    return im;
}

Image read_float(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) return Image();
    const OIIO::ImageSpec& s = in->spec();
    Image im(s.full_width > 0 ? Box{s.full_x, s.full_y, s.full_x + s.full_width, s.full_y + s.full_height}
                              : Box{0, 0, s.width, s.height},
             Box{s.x, s.y, s.x + s.width, s.y + s.height}, Init::Uninitialized);
    if (s.nchannels != 4) return Image();
    in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, im.pixels());
    return im;
}

// 8-bit, the stored bytes themselves (no association on read).
std::vector<std::uint8_t> read_u8(const std::string& path, int& w, int& h) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in || in->spec().nchannels != 4) return {};
    w = in->spec().width, h = in->spec().height;
    std::vector<std::uint8_t> v(std::size_t(w) * h * 4);
    in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, v.data());
    return v;
}
void write_u8(const std::vector<std::uint8_t>& v, int w, int h, const std::string& path) {
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::UINT8);
    spec.alpha_channel = 3;
    spec.attribute("oiio:UnassociatedAlpha", 1);  // the bytes are straight alpha already
    spec.attribute("png:compressionLevel", 1);
    out->open(path, spec);
    out->write_image(OIIO::TypeDesc::UINT8, v.data());
    out->close();
}

double srgb_encode(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }
double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// The PNG layers: straight sRGB bytes made from the float layers, and what they decode to
// (premultiplied linear, in double).
struct U8Layer {
    std::vector<std::uint8_t> bytes;
    std::vector<D4> decoded;
};
U8Layer to_u8(const Image& im) {
    U8Layer L;
    const std::size_t n = im.pixel_count();
    L.bytes.resize(n * 4);
    L.decoded.resize(n);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
        const float* p = im.pixels() + i * 4;
        const double a = clamp01(p[3]);
        const int a8 = int(std::lround(a * 255));
        std::uint8_t* b = &L.bytes[i * 4];
        b[3] = std::uint8_t(a8);
        const double ad = a8 / 255.0;
        for (int k = 0; k < 3; ++k) {
            const double C = a > 0 ? clamp01(p[k] / a) : 0;
            b[k] = std::uint8_t(std::lround(srgb_encode(C) * 255));
            L.decoded[i][std::size_t(k)] = srgb_decode(b[k] / 255.0) * ad;
        }
        L.decoded[i][3] = ad;
    });
    return L;
}

// How many of an 8-bit result's bytes are the round-to-nearest of the exact value
// (colour counted only where the exact alpha is > 0: at alpha 0 colour is undefined).
void rounding(const std::vector<std::uint8_t>& got, const std::vector<D4>& exact, Err& e, const std::string& who) {
    std::int64_t n = 0, ok = 0, near = 0;
    int shown = 0;
    double max_abs = 0, sum = 0;
    for (std::size_t i = 0; i < exact.size(); ++i) {
        const D4& x = exact[i];
        const double a = clamp01(x[3]);
        for (int k = 0; k < 4; ++k) {
            double v;
            if (k == 3) v = a;
            else if (a > 0) v = srgb_encode(clamp01(x[std::size_t(k)] / a));
            else continue;
            const int want = int(std::lround(v * 255));
            const int have = got[i * 4 + std::size_t(k)];
            ++n;
            ok += have == want;
            if (have != want) {
                const double tie = std::fabs(v * 255 - (std::floor(v * 255) + 0.5));
                e.worst_miss = std::isnan(e.worst_miss) ? tie : std::max(e.worst_miss, tie);
            }
            if (have != want && shown++ < 3)  // say which bytes, for whoever fixes it
                std::fprintf(stderr, "    %s: pixel %zu channel %d is %d, exact %.6f*255 = %.4f rounds to %d (alpha %.6f)\n",
                             who.c_str(), i, k, have, v, v * 255, want, a);
            near += std::abs(have - want) <= 1;
            const double d = std::fabs(have / 255.0 - v);
            max_abs = std::max(max_abs, d);
            sum += d;
        }
    }
    e.valid = true;
    e.rounded_pct = 100.0 * double(ok) / double(std::max<std::int64_t>(n, 1));
    e.within1_pct = 100.0 * double(near) / double(std::max<std::int64_t>(n, 1));
    e.max_abs = max_abs;
    e.mean_abs = sum / double(std::max<std::int64_t>(n, 1));
}

// End-to-end rows by name (--only e2e runs them all): exrchain, exrzip, exrhalf, pngchain,
// logo, pngdissolve.
const char* const e2e_rows[] = {"exrchain", "exrzip", "exrhalf", "pngchain", "logo", "pngdissolve"};
bool e2e_wanted(const std::string& row) {
    const std::string list = "," + S.only + ",";
    return S.only.empty() || list.find(",e2e,") != std::string::npos || list.find("," + row + ",") != std::string::npos;
}

// One end-to-end workload: each command run S.e2e_reps times, interleaved pair by pair with
// the others; `check` gives each command's error once its output exists.
struct CodecCmd {
    std::string run;
    std::vector<std::string> argv;
};
void run_codec_case(const std::string& workload, const std::vector<CodecCmd>& cmds, double mpix,
                    const std::function<void(std::size_t, Row&)>& check) {
    const std::string log = S.work + "/commands.log";
    std::vector<std::function<void()>> fns;
    std::vector<std::vector<double>> rss(cmds.size());
    std::vector<int> status(cmds.size(), 0);
    for (std::size_t i = 0; i < cmds.size(); ++i)
        fns.push_back([&, i] {
            const RunResult r = run_command(cmds[i].argv, log);
            rss[i].push_back(r.rss_mb);
            status[i] = status[i] ? status[i] : r.status;
        });
    auto t = measure(S.e2e_reps, fns);
    for (std::size_t i = 0; i < cmds.size(); ++i) {
        Row r;
        r.workload = workload;
        r.run = cmds[i].run;
        r.median_s = median(t[i]);
        r.ratio = pair_ratio(t[i], t[0]);
        r.rss_mb = median(rss[i]);
        r.mpix = mpix;
        if (status[i]) r.note = "FAILED (exit status " + std::to_string(status[i]) + ", see commands.log)";
        else check(i, r);
        add(r);
    }
}

// Straight 8-bit RGB of a file as OpenImageIO decodes it (a JPEG).
std::vector<std::uint8_t> read_rgb8(const std::string& path, int& w, int& h) {
    auto in = OIIO::ImageInput::open(path);
    if (!in || in->spec().nchannels != 3) return {};
    w = in->spec().width, h = in->spec().height;
    std::vector<std::uint8_t> v(std::size_t(w) * h * 3);
    in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, v.data());
    return v;
}

// A 512² PNG logo (the top-left of layer 1, in a transparent frame of the plate's size) over
// a 4K JPEG plate (layer 8 over black), to JPEG, against vips composite2 (its default:
// compositing in sRGB) and oiiotool. Error: of the decoded output against the exact linear composite, over black,
// sRGB-encoded (JPEG's own loss included, the same quality 95 for everyone).
void bench_logo_jpeg(const std::vector<U8Layer>& u8, int w, int h) {
    const std::string W = S.work;
    const int lw = std::min(512, w), lh = std::min(512, h);
    {
        // The logo file is a frame of the plate's size, transparent outside its 512² corner:
        // a PNG has no data window, and comp composites images of one frame.
        std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3), logo(std::size_t(w) * h * 4, 0);
        for (std::size_t i = 0; i < std::size_t(w) * h; ++i)  // over black: colour times alpha, in sRGB bytes
            for (int k = 0; k < 3; ++k)
                rgb[i * 3 + k] = std::uint8_t(std::lround(srgb_encode(u8.back().decoded[i][std::size_t(k)]) * 255));
        for (int y = 0; y < lh; ++y)
            std::memcpy(&logo[std::size_t(y) * w * 4], &u8[0].bytes[std::size_t(y) * w * 4], std::size_t(lw) * 4);
        auto out = OIIO::ImageOutput::create(W + "/plate.jpg");
        OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
        spec.attribute("CompressionQuality", 95);
        out->open(W + "/plate.jpg", spec);
        out->write_image(OIIO::TypeDesc::UINT8, rgb.data());
        out->close();
        write_u8(logo, w, h, W + "/logo.png");
    }
    int pw = 0, ph = 0;
    const std::vector<std::uint8_t> plate = read_rgb8(W + "/plate.jpg", pw, ph);
    std::vector<double> exact(std::size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = std::size_t(y) * w + x;
            D4 b{srgb_decode(plate[i * 3] / 255.0), srgb_decode(plate[i * 3 + 1] / 255.0),
                 srgb_decode(plate[i * 3 + 2] / 255.0), 1};
            if (x < lw && y < lh) b = ref_over(u8[0].decoded[std::size_t(y) * w + x], b);
            for (int k = 0; k < 3; ++k) exact[i * 3 + k] = srgb_encode(clamp01(b[std::size_t(k)]));
        }
    const std::vector<std::string> outs{W + "/o_logo_comp.jpg", W + "/o_logo_vips.jpg", W + "/o_logo_oiio.jpg"};
    const std::vector<CodecCmd> cmds{
        {"comp", {S.comp_exe, "--threads", std::to_string(S.threads), "-o", outs[0], "-e", "Logo over Plate",
                  "Logo=" + W + "/logo.png", "Plate=" + W + "/plate.jpg"}},
        {"vips composite2 (compositing in sRGB, its default)",
         {"vips", "composite2", W + "/plate.jpg", W + "/logo.png", outs[1] + "[Q=95]", "over"}},
        {"oiiotool (linearized)",
         {"oiiotool", "--threads", std::to_string(S.threads), W + "/logo.png", "--colorconvert:unpremult=1", "sRGB",
          "linear", W + "/plate.jpg", "--ch", "R,G,B,A=1.0", "--colorconvert", "sRGB", "linear", "--over", "--colorconvert", "linear", "sRGB",
          "--attrib", "CompressionQuality", "95", "-d", "uint8", "-o", outs[2]}}};
    run_codec_case("512² logo over a " + std::to_string(w) + "×" + std::to_string(h) + " JPEG, JPEG out", cmds,
                   double(lw) * lh / 1e6, [&](std::size_t i, Row& r) {
                       int gw = 0, gh = 0;
                       const std::vector<std::uint8_t> got = read_rgb8(outs[i], gw, gh);
                       if (gw != w || gh != h) {
                           r.note = "unreadable output";
                           return;
                       }
                       double mx = 0, sum = 0;
                       for (std::size_t k = 0; k < got.size(); ++k) {
                           const double d = std::fabs(got[k] / 255.0 - exact[k]);
                           mx = std::max(mx, d), sum += d;
                       }
                       r.err.valid = true, r.err.max_abs = mx, r.err.mean_abs = sum / double(got.size());
                       r.note = "lossy: JPEG q95 in every output";
                   });
}

// 48 frames of dissolve(S, t) plus dissolve(D, 1-t) at 1920×1080 (or the quick size's half),
// 8-bit PNG sequences in and out; oiiotool one process per frame, as a shell loop. Error:
// frame 24 against the exact result.
void bench_dissolve_png(const std::vector<U8Layer>& u8, int w, int h) {
    const std::string W = S.work + "/dissolve";
    fs::create_directories(W);
    const int dw = std::min(1920, w), dh = std::min(1080, h);
    auto crop = [&](const U8Layer& L, std::vector<D4>* dec) {
        std::vector<std::uint8_t> v(std::size_t(dw) * dh * 4);
        for (int y = 0; y < dh; ++y) {
            std::memcpy(&v[std::size_t(y) * dw * 4], &L.bytes[std::size_t(y) * w * 4], std::size_t(dw) * 4);
            for (int x = 0; x < dw; ++x) dec->push_back(L.decoded[std::size_t(y) * w + x]);
        }
        return v;
    };
    std::vector<D4> ds, dd;
    write_u8(crop(u8[0], &ds), dw, dh, W + "/S.png");
    write_u8(crop(u8[1], &dd), dw, dh, W + "/D.png");
    char name[64];
    for (int f = 1; f <= 48; ++f)
        for (const char* c : {"S", "D"}) {  // a sequence of hard links: every frame is decoded
            std::snprintf(name, sizeof name, "/%s.%04d.png", c, f);
            std::error_code ec;
            fs::remove(W + name, ec);
            fs::create_hard_link(W + "/" + c + ".png", W + name);
        }
    std::string loop = "for f in $(seq -w 1 48); do t=$(awk \"BEGIN{print ($f-1)/47}\"); u=$(awk \"BEGIN{print 1-$t}\"); "
                       "oiiotool --threads " + std::to_string(S.threads) + " " + W + "/S.00$f.png "
                       "--colorconvert:unpremult=1 sRGB linear --mulc $t " + W + "/D.00$f.png "
                       "--colorconvert:unpremult=1 sRGB linear --mulc $u --add --colorconvert:unpremult=1 linear sRGB "
                       "-d uint8 -o " + W + "/o_oiio.00$f.png || exit 1; done";
    const std::vector<CodecCmd> cmds{
        {"comp --frames 1-48",
         {S.comp_exe, "--threads", std::to_string(S.threads), "--frames", "1-48", "-e",
          "t = (frame-1)/47; dissolve(S, t) plus dissolve(D, 1-t)", "S=" + W + "/S.####.png", "D=" + W + "/D.####.png",
          "-o", W + "/o_comp.####.png"}},
        {"oiiotool, one process per frame (linearized)", {"sh", "-c", loop}}};
    const double t24 = 23.0 / 47;
    std::vector<D4> exact(ds.size());
    for (std::size_t i = 0; i < ds.size(); ++i)
        for (int k = 0; k < 4; ++k) exact[i][std::size_t(k)] = t24 * ds[i][std::size_t(k)] + (1 - t24) * dd[i][std::size_t(k)];
    run_codec_case("48-frame dissolve " + std::to_string(dw) + "×" + std::to_string(dh) + ", 8-bit PNG in/out", cmds,
                   48.0 * dw * dh / 1e6, [&](std::size_t i, Row& r) {
                       int gw = 0, gh = 0;
                       const auto bytes = read_u8(W + (i == 0 ? "/o_comp.0024.png" : "/o_oiio.0024.png"), gw, gh);
                       if (gw == dw && gh == dh) rounding(bytes, exact, r.err, r.run);
                       else r.note = "unreadable output";
                   });
}

void bench_e2e(const std::vector<Image>& L) {
    const int w = L[0].data().width(), h = L[0].data().height(), n = int(L.size());
    const Box frame = L[0].display();
    const std::string W = S.work;
    const std::string log = W + "/commands.log";
    std::fprintf(stderr, "writing inputs to %s ...\n", W.c_str());
    for (int k = 0; k < n; ++k) {
        const std::string base = W + "/L" + std::to_string(k + 1);
        write_exr(L[std::size_t(k)], base + ".exr", "none");
        write_exr(L[std::size_t(k)], base + ".zip.exr", "zip");
        write_vips(L[std::size_t(k)], base + ".v");
    }
    std::vector<U8Layer> u8;
    for (int k = 0; k < n; ++k) {
        u8.push_back(to_u8(L[std::size_t(k)]));
        write_u8(u8.back().bytes, w, h, W + "/L" + std::to_string(k + 1) + ".png");
    }
    // The script, the bindings and the peers' command lines for one input kind.
    std::string script;
    for (int k = 1; k <= n; ++k) script += (k > 1 ? " over L" : "L") + std::to_string(k);
    auto comp_cmd = [&](const std::string& ext, const std::string& out, std::vector<std::string> extra,
                        const std::string& exe = S.comp_exe) {
        std::vector<std::string> c{exe, "--threads", std::to_string(S.threads), "-o", out};
        c.insert(c.end(), extra.begin(), extra.end());
        c.push_back("-e");
        c.push_back(script);
        for (int k = 1; k <= n; ++k) c.push_back("L" + std::to_string(k) + "=" + W + "/L" + std::to_string(k) + ext);
        return c;
    };
    // oiiotool's --over is (second from top) over (top): push L1..Ln, then n-1 --over gives
    // L1 over (L2 over (... over Ln)) (checked with a 1-pixel test, see README).
    auto oiio_cmd = [&](const std::string& ext, const std::string& out, std::vector<std::string> per_input,
                        std::vector<std::string> before_out) {
        std::vector<std::string> c{"oiiotool", "--threads", std::to_string(S.threads)};
        for (int k = 1; k <= n; ++k) {
            c.push_back(W + "/L" + std::to_string(k) + ext);
            c.insert(c.end(), per_input.begin(), per_input.end());
        }
        for (int k = 1; k < n; ++k) c.push_back("--over");
        c.insert(c.end(), before_out.begin(), before_out.end());
        c.push_back("-o");
        c.push_back(out);
        return c;
    };
    // vips composite: in[0] is the bottom, so Ln first; premultiplied scRGB, its native .v.
    auto vips_cmd = [&](const std::string& ext, const std::string& out, bool premultiplied) {
        std::string list, modes;
        for (int k = n; k >= 1; --k) list += (k < n ? " " : "") + W + "/L" + std::to_string(k) + ext;
        for (int k = 1; k < n; ++k) modes += k > 1 ? " 2" : "2";  // VIPS_BLEND_MODE_OVER
        std::vector<std::string> c{"vips", "composite", list, out, modes, "--compositing-space", "scrgb"};
        if (premultiplied) c.push_back("--premultiplied");
        return c;
    };
    // The bound for commands: read the same input files from the page cache (2 threads, big
    // reads into a reused buffer) and write a file of the output's size. No decoding, no
    // compositing: what moving the bytes costs.
    const std::size_t floats = std::size_t(w) * h * 4;
    std::vector<char> sink_out(floats * 4, 1);
    auto file_bound = [&](const std::string& ext, std::size_t out_bytes) {
        with_threads(S.threads, [&] {
            tbb::parallel_for(0, n, [&](int k) {
                std::vector<char> buf(1 << 22);
                const int fd = ::open((W + "/L" + std::to_string(k + 1) + ext).c_str(), O_RDONLY);
                if (fd < 0) return;
                while (::read(fd, buf.data(), buf.size()) > 0) {
                }
                ::close(fd);
            });
        });
        const int fd = ::open((W + "/bound.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            std::size_t done = 0;
            while (done < out_bytes) {
                const ssize_t k = ::write(fd, sink_out.data() + done, std::min<std::size_t>(out_bytes - done, 1 << 22));
                if (k <= 0) break;
                done += std::size_t(k);
            }
            ::close(fd);
        }
    };

    auto ref_f = [&](int x, int y) { return ref_chain(L, x, y); };
    struct Cmd {
        std::string run;
        std::vector<std::string> argv;
        std::string out;
        enum Kind { Float, Half, Vips, U8 } kind;
        std::vector<std::string> then{};  // a second command, timed with the first
    };
    struct Case {
        std::string workload;
        std::vector<Cmd> cmds;
        std::string tag;  // for the plot
    };
    const std::string ns = std::to_string(n);
    std::vector<Case> cases = {
        {ns + "-layer chain, float EXR (none)",
         {{"comp", comp_cmd(".exr", W + "/o_comp.exr", {"--data-type", "float", "--compression", "none"}),
           W + "/o_comp.exr", Cmd::Float},
          {"oiiotool", oiio_cmd(".exr", W + "/o_oiio.exr", {}, {"-d", "float", "--compression", "none"}),
           W + "/o_oiio.exr", Cmd::Float},
          {"vips (.v, premultiplied scRGB)", vips_cmd(".v", W + "/o_vips.v", true), W + "/o_vips.v", Cmd::Vips}},
         "EXR"},
        {ns + "-layer chain, float EXR (zip)",
         {{"comp", comp_cmd(".zip.exr", W + "/o_comp_zip.exr", {"--data-type", "float", "--compression", "zip"}),
           W + "/o_comp_zip.exr", Cmd::Float},
          {"oiiotool", oiio_cmd(".zip.exr", W + "/o_oiio_zip.exr", {}, {"-d", "float", "--compression", "zip"}),
           W + "/o_oiio_zip.exr", Cmd::Float}},
         "EXR zip"},
        {ns + "-layer chain, EXR in, half EXR out",
         {{"comp", comp_cmd(".exr", W + "/o_comp_half.exr", {"--data-type", "half", "--compression", "none"}),
           W + "/o_comp_half.exr", Cmd::Half},
          {"oiiotool", oiio_cmd(".exr", W + "/o_oiio_half.exr", {}, {"-d", "half", "--compression", "none"}),
           W + "/o_oiio_half.exr", Cmd::Half}},
         "EXR→half"},
        {ns + "-layer chain, 8-bit PNG in/out",
         {{"comp", comp_cmd(".png", W + "/o_comp.png", {}), W + "/o_comp.png", Cmd::U8},
          {"oiiotool (linearized)",
           oiio_cmd(".png", W + "/o_oiio.png", {"--colorconvert:unpremult=1", "sRGB", "linear"},
                    {"--colorconvert:unpremult=1", "linear", "sRGB", "-d", "uint8"}),
           W + "/o_oiio.png", Cmd::U8},
          // vips 8.14 saves a float scRGB image to PNG as black, so: composite to .v, then
          // `vips colourspace ... srgb` to the PNG, both timed.
          {"vips (scrgb compositing, then colourspace srgb)", vips_cmd(".png", W + "/o_vips_png.v", false),
           W + "/o_vips.png", Cmd::U8, {"vips", "colourspace", W + "/o_vips_png.v", W + "/o_vips.png", "srgb"}}},
         "PNG 8-bit"},
    };
    // The build before a change, beside comp in the EXR chain rows (--comp-before).
    if (!S.comp_before.empty())
        for (Case& c : cases)
            if (c.tag == "EXR" || c.tag == "EXR zip") {
                const bool zip = c.tag == "EXR zip";
                const std::string ext = zip ? ".zip.exr" : ".exr", out = W + (zip ? "/o_before_zip.exr" : "/o_before.exr");
                c.cmds.insert(c.cmds.begin() + 1,
                              Cmd{"comp before (--comp-before)",
                                  comp_cmd(ext, out, {"--data-type", "float", "--compression", zip ? "zip" : "none"}, S.comp_before),
                                  out, Cmd::Float});
            }
    if (S.quick) cases = {cases[0], cases[3]};  // under a minute: the float and the 8-bit chain
    // The exact 8-bit result: the chain over the decoded bytes.
    std::vector<D4> exact8(std::size_t(w) * h);
    tbb::parallel_for(std::size_t(0), exact8.size(), [&](std::size_t i) {
        D4 acc = u8[std::size_t(n - 1)].decoded[i];
        for (int k = n - 2; k >= 0; --k) acc = ref_over(u8[std::size_t(k)].decoded[i], acc);
        exact8[i] = acc;
    });
    if (e2e_wanted("logo")) bench_logo_jpeg(u8, w, h);
    if (e2e_wanted("pngdissolve")) bench_dissolve_png(u8, w, h);
    std::vector<Case> chosen;
    for (const Case& c : cases) {
        const char* row = c.tag == "EXR" ? "exrchain" : c.tag == "EXR zip" ? "exrzip" : c.tag == "PNG 8-bit" ? "pngchain" : "exrhalf";
        if (e2e_wanted(row)) chosen.push_back(c);
    }
    cases = chosen;
    for (Case& c : cases) {
        std::vector<std::function<void()>> fns;
        std::vector<std::vector<RunResult>> res(c.cmds.size());
        for (std::size_t i = 0; i < c.cmds.size(); ++i)
            fns.push_back([&, i] {
                RunResult r = run_command(c.cmds[i].argv, log);
                if (!c.cmds[i].then.empty()) {
                    const RunResult r2 = run_command(c.cmds[i].then, log);
                    r.status = r.status ? r.status : r2.status;
                    r.rss_mb = std::max(r.rss_mb, r2.rss_mb);
                }
                res[i].push_back(r);
            });
        const bool png = c.workload.find("PNG") != std::string::npos;
        fns.push_back([&, png] { file_bound(png ? ".png" : ".exr", png ? w * h * 4 : floats * 4); });
        auto t = measure(S.e2e_reps, fns);
        const double b = median(t.back());
        for (std::size_t i = 0; i < c.cmds.size(); ++i) {
            const Cmd& cmd = c.cmds[i];
            Row r;
            r.workload = c.workload;
            r.run = cmd.run;
            r.median_s = median(t[i]);
            r.ratio = pair_ratio(t[i], t[0]);
            r.bound_s = b;
            r.mpix = double(w) * h * double(n - 1) / 1e6;
            // The build before a change is not plotted (its tag would be comp's).
            if (cmd.run.rfind("comp before", 0) != 0) r.tag = c.tag + ": " + cmd.run.substr(0, cmd.run.find(' '));
            std::vector<double> rss;
            bool failed = false;
            for (const RunResult& x : res[i]) {
                rss.push_back(x.rss_mb);
                failed |= x.status != 0;
            }
            r.rss_mb = median(rss);
            if (failed) {
                r.note = "FAILED (exit status " + std::to_string(res[i].back().status) + ", see commands.log)";
            } else if (cmd.kind == Cmd::U8) {
                int gw = 0, gh = 0;
                auto bytes = read_u8(cmd.out, gw, gh);
                if (gw == w && gh == h) rounding(bytes, exact8, r.err, cmd.run);
                else r.note = "unreadable output";
            } else {
                Image got = cmd.kind == Cmd::Vips ? read_vips(cmd.out, frame) : read_float(cmd.out);
                if (got.empty()) r.note = "unreadable output";
                else r.err = compare(got, frame, ref_f), r.depth = cmd.kind == Cmd::Half ? 0 : n - 1;
                if (cmd.kind == Cmd::Half) r.note = "ulps are float32 ulps; half rounding is 8192 of them";
            }
            add(r);
        }
    }
}

// ---- the plot's data -------------------------------------------------------------------

// One point per tagged run (the 8-layer chain in memory and end to end, the long chain):
// label, throughput in megapixel-operations per second (output pixels x binary operators,
// so 8 layers and 10,000 layers share an axis), max error, group (0 comp in memory, 1 peer in memory, 2 comp command,
// 3 peer command, 4 long chain).
void write_plot_data(const std::string& path) {
    std::ofstream f(path);
    f << "# label\tMpixel-ops/s\tmax abs error (0 drawn at 1e-10)\tgroup\n";
    for (const Row& r : rows) {
        if (r.tag.empty() || !r.err.valid || !(r.median_s > 0) || r.mpix <= 0) continue;
        const bool e2e = r.workload.find("EXR") != std::string::npos || r.workload.find("PNG") != std::string::npos;
        const bool longc = r.workload.find("layers α") != std::string::npos;
        const bool comp = r.tag.find("comp") != std::string::npos;
        const int group = longc ? 4 : e2e ? (comp ? 2 : 3) : (comp ? 0 : 1);
        std::string label = r.tag;
        for (char& ch : label)
            if (ch == '"') ch = '\'';
        f << '"' << label << "\"\t" << r.mpix / r.median_s << "\t" << std::max(r.err.max_abs, 1e-10) << "\t" << group
          << "\n";
    }
}

std::string self_dir() {
    std::error_code ec;
    fs::path p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string(".") : p.parent_path().string();
}

}  // namespace

int main(int argc, char** argv) {
    const double started = now_s();
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "comp_bench: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "--quick") S.quick = true;
        else if (a == "--reps") S.reps = S.e2e_reps = std::stoi(next());
        else if (a == "--work") S.work = next();
        else if (a == "--comp") S.comp_exe = next();
        else if (a == "--comp-before") S.comp_before = next();
        else if (a == "--results") S.results = next();
        else if (a == "--plot-data") S.plot_data = next();
        else if (a == "--only") S.only = next();
        else if (a == "--threads") S.threads = std::stoi(next());
        else {
            std::fprintf(stderr, "usage: comp_bench [--quick] [--reps N] [--threads N] [--work DIR] [--comp PATH] "
                                 "[--comp-before PATH] [--results FILE] [--plot-data FILE]\n"
                                 "       [--only mem,e2e,over2,chain8,image2,sprites,dissolve,longchain]\n");
            return 2;
        }
    }
    if (S.quick) {
        S.width = 960, S.height = 540, S.seq_width = 480, S.seq_height = 270;
        S.sprite_size = 64, S.chain_layers = 10000, S.chain_size = 16;
        if (S.reps == 5) S.reps = 3;
        if (S.e2e_reps == 3) S.e2e_reps = 2;
    }
    if (S.work.empty()) S.work = (fs::temp_directory_path() / "comp-bench").string();
    if (S.comp_exe.empty()) S.comp_exe = self_dir() + "/../bin/comp";
    fs::create_directories(S.work);
    std::fprintf(stderr, "comp_bench: %d×%d, %d reps in memory, %d end to end, %d threads%s\n", S.width, S.height, S.reps,
                 S.e2e_reps, S.threads, S.quick ? " (quick)" : "");
    // --only takes a comma-separated list: mem (all in-memory), e2e, or single workloads.
    auto want = [&](const char* name) {
        if (S.only.empty()) return true;
        std::string list = "," + S.only + ",";
        const bool mem = list.find(",mem,") != std::string::npos;
        const std::string n = name;
        return list.find("," + n + ",") != std::string::npos || (mem && n != "e2e");
    };
    std::vector<Image> L;
    bool e2e = want("e2e");
    for (const char* row : e2e_rows) e2e |= !S.only.empty() && ("," + S.only + ",").find(std::string(",") + row + ",") != std::string::npos;
    if (want("over2") || want("chain8") || e2e)
        for (int k = 0; k < 8; ++k) L.push_back(chain_layer(S.width, S.height, k + 1));
    if (want("over2")) bench_over2(L);
    if (want("chain8")) bench_chain(L, "8-layer over chain");
    if (want("image2")) bench_image2();
    if (want("sprites")) bench_sprites();
    if (want("dissolve")) bench_dissolve();
    if (want("longchain")) bench_long_chain();
    if (e2e) {
        if (fs::exists(S.comp_exe)) bench_e2e(L);
        else std::fprintf(stderr, "comp_bench: no comp command at %s: end-to-end part skipped\n", S.comp_exe.c_str());
    }
    std::ostringstream head;
    head << "Sizes: " << S.width << "×" << S.height << " float RGBA" << (S.quick ? " (--quick)" : "") << "; " << S.threads
         << " threads; medians of " << S.reps << " reps in memory, " << S.e2e_reps << " end to end.\n\n";
    head << "Whole run: " << num("%.0f", now_s() - started) << " s.\n\n";
    const std::string t = head.str() + table();
    std::cout << t;
    if (!S.results.empty()) std::ofstream(S.results) << t;
    if (!S.plot_data.empty()) write_plot_data(S.plot_data);
    return 0;
}

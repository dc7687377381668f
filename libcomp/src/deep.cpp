// comp — deep images (comp/deep.h): storage, and the operations of OpenEXR's
// "Interpreting OpenEXR Deep Pixels". Every operation runs one per-pixel step, `resolve`:
// sanitize depths, split volumes at every other sample's front and back, sort, and group
// coincident pieces; tidy, merge, holdout and flatten differ only in what they do with the
// groups. The numerics of the hard cases are stated in docs/numerical-policy.md.
#include "comp/deep.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "comp/error.h"
#include "comp/limits.h"
#include "pages.h"

namespace comp {

DeepImage::DeepImage(const Box& display, const Box& data, const std::vector<std::uint32_t>& counts) {
    reset(display, data, counts);
}

void DeepImage::reset(const Box& display, const Box& data, const std::vector<std::uint32_t>& counts) {
    display_ = display;
    data_ = data;
    if (std::int64_t(counts.size()) != data.area())
        throw Error("deep image: " + std::to_string(counts.size()) + " sample counts for a data window of " +
                    std::to_string(data.area()) + " pixels");
    const std::size_t pixels = counts.size();
    reserve_memory(checked_mul<std::size_t>(pixels + 1, sizeof(std::uint64_t), "a deep image's offsets"),
                   "the sample offsets of a deep image of " + std::to_string(pixels) + " pixels");
    detail::reserve_fresh(offsets_, pixels + 1);  // a reused image keeps its arrays; a new one gets huge pages
    offsets_.resize(pixels + 1);
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
        offsets_[i] = total;
        total = checked_add<std::uint64_t>(total, counts[i], "a deep image's sample count");
    }
    offsets_[pixels] = total;
    const std::size_t bytes = checked_mul<std::size_t>(std::size_t(total), sizeof(DeepSample), "a deep image's samples");
    reserve_memory(bytes, "a deep image of " + std::to_string(total) + " samples");
    if (total > samples_.capacity()) detail::reserve_fresh(samples_, std::size_t(total + total / 4));  // and the next band's
    samples_.assign(std::size_t(total), DeepSample{});
}

DeepImage::DeepImage(const Box& display, const Box& data, std::vector<std::uint64_t> offsets,
                     std::vector<DeepSample> samples)
    : display_(display), data_(data), offsets_(std::move(offsets)), samples_(std::move(samples)) {
    if (std::int64_t(offsets_.size()) != data.area() + 1 || offsets_.front() != 0 || offsets_.back() != samples_.size())
        throw Error("deep image: offsets do not index the samples of a data window of " + std::to_string(data.area()) +
                    " pixels");
}

namespace {

constexpr float inf = std::numeric_limits<float>::infinity();

// One piece of a sample after splitting; `src` says which operand it came from (0: A, 1: B).
struct Piece {
    float z, zback;
    double r, g, b, a;
    int src;
};

double clamp01(double a) { return a > 1 ? 1 : a > 0 ? a : 0; }  // NaN -> 0

// NaN depths become +inf (farthest: the colour is kept, behind everything); a back in
// front of its front becomes a point sample.
DeepSample sanitized(DeepSample s) {
    if (std::isnan(s.z)) s.z = inf;
    if (std::isnan(s.zback)) s.zback = inf;
    if (!(s.zback >= s.z)) s.zback = s.z;
    return s;
}

bool volumetric(const DeepSample& s) { return s.z < s.zback && std::isfinite(s.z) && std::isfinite(s.zback); }

// The part [z0, z1] of a volume of uniform density: alpha 1 - (1-a)^t for the fraction t of
// its thickness, written with log1p/expm1 so that alpha near 1 keeps its digits; alpha 1
// stays 1 in every piece (the textbook formula's log(1-a) is -inf there); alpha 0 scales
// colour by t (an emitting, non-absorbing volume).
Piece piece_of(const DeepSample& s, float z0, float z1, int src) {
    const double t = (double(z1) - z0) / (double(s.zback) - s.z);
    const double a = clamp01(s.a);
    double ap, scale;
    if (a >= 1) {
        ap = 1;
        scale = 1;
    } else if (a > 0) {
        ap = -std::expm1(t * std::log1p(-a));
        scale = ap / a;
    } else {
        ap = 0;
        scale = t;
    }
    return {z0, z1, s.r * scale, s.g * scale, s.b * scale, ap, src};
}

// Per-thread scratch for one pixel: the pieces of its samples, split and sorted.
struct Resolver {
    std::vector<float> bounds;
    std::vector<Piece> pieces;

    void add_bounds(const DeepSample* s, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) {
            const DeepSample d = sanitized(s[i]);
            bounds.push_back(d.z);
            bounds.push_back(d.zback);
        }
    }
    // The bounds strictly inside a volume: where it is split.
    std::pair<std::vector<float>::const_iterator, std::vector<float>::const_iterator> inside(const DeepSample& d) const {
        auto lo = std::upper_bound(bounds.begin(), bounds.end(), d.z);
        return {lo, std::lower_bound(lo, bounds.end(), d.zback)};
    }
    std::size_t piece_count(const DeepSample* s, std::size_t n) const {
        std::size_t count = n;
        for (std::size_t i = 0; i < n; ++i) {
            const DeepSample d = sanitized(s[i]);
            if (volumetric(d)) {
                auto [lo, hi] = inside(d);
                count += std::size_t(hi - lo);
            }
        }
        return count;
    }
    void add_pieces(const DeepSample* s, std::size_t n, int src) {
        for (std::size_t i = 0; i < n; ++i) {
            const DeepSample d = sanitized(s[i]);
            if (!volumetric(d)) {
                pieces.push_back({d.z, d.zback, d.r, d.g, d.b, d.a, src});
                continue;
            }
            auto [lo, hi] = inside(d);
            if (lo == hi) {  // nothing inside: the sample as it is, unsplit
                pieces.push_back({d.z, d.zback, d.r, d.g, d.b, d.a, src});
                continue;
            }
            float z0 = d.z;
            for (auto it = lo; it != hi; ++it) {
                pieces.push_back(piece_of(d, z0, *it, src));
                z0 = *it;
            }
            pieces.push_back(piece_of(d, z0, d.zback, src));
        }
    }
    // Splits and sorts the samples of one pixel of A (and B): afterwards `pieces` holds
    // runs of coincident pieces in increasing depth, and no two runs overlap.
    void resolve(const DeepSample* a, std::size_t na, const DeepSample* b, std::size_t nb) {
        bounds.clear();
        pieces.clear();
        // Only volumes are split, so a pixel of point samples (hard surfaces: the common
        // case) needs no bounds.
        const bool volumes = any_volume(a, na) || any_volume(b, nb);
        if (volumes) {
            add_bounds(a, na);
            add_bounds(b, nb);
            std::sort(bounds.begin(), bounds.end());
            bounds.erase(std::unique(bounds.begin(), bounds.end()), bounds.end());
        }
        // Splitting makes up to 2n - 1 pieces of each of n overlapping volumes: counted
        // first, so a pixel of many overlapping volumes is refused by the budget, not the OOM killer.
        const std::size_t count = volumes ? piece_count(a, na) + piece_count(b, nb) : na + nb;
        if (count > 65536)
            reserve_memory(checked_mul<std::size_t>(count, sizeof(Piece), "a deep pixel's pieces"),
                           "splitting a deep pixel into " + std::to_string(count) + " pieces");
        pieces.reserve(count);
        add_pieces(a, na, 0);
        add_pieces(b, nb, 1);
        sort_pieces();
    }
    static bool any_volume(const DeepSample* s, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i)
            if (volumetric(sanitized(s[i]))) return true;
        return false;
    }
    // Stable, by (z, zback). A few pieces of two sorted operands (a renderer's tidy output):
    // insertion sort, which allocates nothing and is linear on sorted runs; many: merge sort.
    void sort_pieces() {
        auto before = [](const Piece& p, const Piece& q) { return p.z < q.z || (p.z == q.z && p.zback < q.zback); };
        if (pieces.size() > 64) return std::stable_sort(pieces.begin(), pieces.end(), before);
        for (std::size_t i = 1; i < pieces.size(); ++i) {
            const Piece p = pieces[i];
            std::size_t j = i;
            for (; j > 0 && before(p, pieces[j - 1]); --j) pieces[j] = pieces[j - 1];
            pieces[j] = p;
        }
    }
    // Calls f(first, last) for each run of coincident pieces, nearest first.
    template <class F>
    void for_each_group(F f) const {
        for (std::size_t i = 0; i < pieces.size();) {
            std::size_t j = i + 1;
            while (j < pieces.size() && pieces[j].z == pieces[i].z && pieces[j].zback == pieces[i].zback) ++j;
            f(pieces.data() + i, pieces.data() + j);
            i = j;
        }
    }
};

// What a run of coincident pieces is when merged (OpenEXR's rule: absorbances add, each
// piece's colour weighted by its share of the absorbance), and the share of the pieces
// from `only` (-1: all). Opaque pieces (alpha >= 1) hide the others and share equally.
struct Merged {
    double r = 0, g = 0, b = 0, a = 0;  // the share of `only`
    double alpha = 0;                   // the whole run's alpha
    bool any = false;                   // a piece from `only` is in the run
};

Merged merge_group(const Piece* p, const Piece* e, int only) {
    Merged m;
    auto take = [&](const Piece& q, double w, double alpha) {
        if (only >= 0 && q.src != only) return;
        m.any = true;
        m.r += q.r * w;
        m.g += q.g * w;
        m.b += q.b * w;
        m.a += alpha * w;
    };
    if (e - p == 1) {  // the common case, exact: nothing to merge
        m.alpha = clamp01(p->a);
        take(*p, 1, p->a);
        return m;
    }
    int opaque = 0;
    double u = 0;
    for (const Piece* q = p; q != e; ++q) {
        const double a = clamp01(q->a);
        if (a >= 1) ++opaque;
        else u -= std::log1p(-a);
    }
    if (opaque > 0) {
        m.alpha = 1;
        for (const Piece* q = p; q != e; ++q)
            if (clamp01(q->a) >= 1) take(*q, 1.0 / opaque, 1);
            else if (only < 0 || q->src == only) m.any = true;
        return m;
    }
    m.alpha = -std::expm1(-u);
    for (const Piece* q = p; q != e; ++q) {
        const double a = clamp01(q->a);
        // u_i / a_i -> 1 as a_i -> 0; with no absorbance at all, colours simply add.
        const double ui = -std::log1p(-a);
        const double w = u > 0 ? (a > 0 ? ui / a : 1.0) * m.alpha / u : 1.0;
        take(*q, w, a);
    }
    return m;
}

DeepSample to_sample(const Piece& p, const Merged& m, double scale) {
    return {float(m.r * scale), float(m.g * scale), float(m.b * scale), float(m.a * scale), p.z, p.zback};
}

struct Pixels {
    const DeepSample* s = nullptr;
    std::size_t n = 0;
};

Pixels pixel_of(const DeepImage& d, int x, int y) {
    if (!d.data().contains(x, y)) return {};
    const std::size_t i = d.index(x, y);
    return {d.samples(i), d.count(i)};
}

// Builds a deep image over `data` whose pixel (x, y) is what fn(x, y, resolver, out)
// appends to `out`; rows in parallel, then one prefix sum and one copy.
template <class Fn>
DeepImage build(const Box& display, const Box& data, Fn fn) {
    const int h = data.height(), w = data.width();
    std::vector<std::vector<DeepSample>> rows(std::size_t(std::max(h, 0)));
    std::vector<std::uint64_t> offsets(std::size_t(data.area()) + 1, 0);
    tbb::enumerable_thread_specific<Resolver> resolvers;
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& r) {
        Resolver& res = resolvers.local();
        for (int row = r.begin(); row != r.end(); ++row) {
            std::vector<DeepSample>& out = rows[std::size_t(row)];
            for (int col = 0; col < w; ++col) {
                const std::size_t before = out.size();
                fn(data.x0 + col, data.y0 + row, res, out);
                offsets[std::size_t(row) * w + col + 1] = out.size() - before;
            }
        }
    });
    for (std::size_t i = 1; i < offsets.size(); ++i) offsets[i] += offsets[i - 1];
    const std::uint64_t total = offsets.back();
    reserve_memory(checked_mul<std::size_t>(std::size_t(total), sizeof(DeepSample), "a deep result's samples"),
                   "a deep result of " + std::to_string(total) + " samples");
    std::vector<DeepSample> samples;
    samples.reserve(std::size_t(total));
    for (auto& row : rows) {
        samples.insert(samples.end(), row.begin(), row.end());
        std::vector<DeepSample>().swap(row);
    }
    return DeepImage(display, data, std::move(offsets), std::move(samples));
}

void require_same_display(const DeepImage& a, const DeepImage& b, const char* op) {
    if (!(a.display() == b.display()))
        throw Error(std::string(op) + ": display windows differ (" + to_string(a.display()) + " and " +
                    to_string(b.display()) + ")");
}

}  // namespace

DeepImage tidy(const DeepImage& d) {
    return build(d.display(), d.data(), [&](int x, int y, Resolver& res, std::vector<DeepSample>& out) {
        Pixels p = pixel_of(d, x, y);
        res.resolve(p.s, p.n, nullptr, 0);
        res.for_each_group([&](const Piece* f, const Piece* e) { out.push_back(to_sample(*f, merge_group(f, e, -1), 1)); });
    });
}

DeepImage deep_merge(const DeepImage& a, const DeepImage& b) {
    require_same_display(a, b, "deep merge");
    return build(a.display(), hull(a.data(), b.data()), [&](int x, int y, Resolver& res, std::vector<DeepSample>& out) {
        Pixels pa = pixel_of(a, x, y), pb = pixel_of(b, x, y);
        res.resolve(pa.s, pa.n, pb.s, pb.n);
        res.for_each_group([&](const Piece* f, const Piece* e) { out.push_back(to_sample(*f, merge_group(f, e, -1), 1)); });
    });
}

DeepImage deep_holdout(const DeepImage& a, const DeepImage& b) {
    require_same_display(a, b, "deep holdout");
    return build(a.display(), a.data(), [&](int x, int y, Resolver& res, std::vector<DeepSample>& out) {
        Pixels pa = pixel_of(a, x, y), pb = pixel_of(b, x, y);
        res.resolve(pa.s, pa.n, pb.s, pb.n);
        // A's share of each run, as the merge would show it (times the transmission of A
        // and B in front), is what flatten(result) must give; each emitted sample is that
        // divided by the transmission of the samples emitted before it.
        double ta = 1, tb = 1, emitted = 1;
        res.for_each_group([&](const Piece* f, const Piece* e) {
            const Merged mine = merge_group(f, e, 0);
            if (mine.any && emitted > 0) {
                const double shown = ta * tb;
                out.push_back(to_sample(*f, mine, shown / emitted));
                emitted -= clamp01(mine.a) * shown;
            }
            for (const Piece* q = f; q != e; ++q) (q->src == 0 ? ta : tb) *= 1 - clamp01(q->a);
        });
    });
}

namespace {

// One merged run composited under what is in front of it (front-to-back over, in double):
// the one step every flatten takes, so the two paths below do the same arithmetic.
void composite_under(double c[4], float& z, const Merged& m, float front) {
    const double t = 1 - clamp01(c[3]);  // alpha clamped in the factor only
    c[0] += t * m.r;
    c[1] += t * m.g;
    c[2] += t * m.b;
    c[3] += t * m.a;
    if (z == inf && m.alpha > 0) z = front;
}

// The flatten of a pixel whose samples are points, each operand's in increasing depth with
// none at the same depth (a renderer's tidy output: the common case), without splitting
// or sorting: the two lists merged by depth, each sample a run of one piece, composited as
// it comes, the same arithmetic in the same order as resolve() and for_each_group() give.
// False, with c and z to be discarded, where that does not hold (a volume, a NaN depth,
// samples out of order or at one depth): the caller takes the general path.
bool flatten_points(const Pixels& a, const Pixels& b, double c[4], float& z) {
    std::size_t i = 0, j = 0;
    float last = -inf;
    for (bool first = true; i < a.n || j < b.n; first = false) {
        const DeepSample* s;
        if (j == b.n || (i < a.n && a.s[i].z < b.s[j].z)) s = &a.s[i++];
        else if (i == a.n || b.s[j].z < a.s[i].z) s = &b.s[j++];
        else return false;  // coincident (or NaN) depths: merged by the general path
        if (!(s->z == s->zback) || (!first && !(s->z > last))) return false;
        last = s->z;
        Merged m;
        m.r = s->r, m.g = s->g, m.b = s->b, m.a = s->a;
        m.alpha = clamp01(s->a);
        composite_under(c, z, m, s->z);
    }
    return true;
}

// Fills `out` over its data window: pixel (x, y) is the front-to-back over, in double, of
// the runs of the samples pixels(x, y) gives (one operand's, or two merged); its depth (when
// out has a depth channel) the Z of the nearest run with alpha > 0. Every pixel is written.
template <class PixelsAt>
void flatten_with(Image& out, PixelsAt pixels) {
    const Box data = out.data();
    const int w = data.width();
    tbb::enumerable_thread_specific<Resolver> resolvers;
    tbb::parallel_for(tbb::blocked_range<int>(data.y0, data.y1, 4), [&](const tbb::blocked_range<int>& r) {
        Resolver& res = resolvers.local();
        for (int y = r.begin(); y != r.end(); ++y) {
            float* row = out.row(y);
            float* zrow = out.has_depth() ? out.depth_row(y) : nullptr;
            for (int col = 0; col < w; ++col) {
                const auto [pa, pb] = pixels(data.x0 + col, y);
                double c[4] = {0, 0, 0, 0};
                float z = inf;
                if (!flatten_points(pa, pb, c, z)) {
                    std::fill_n(c, 4, 0.0);
                    z = inf;
                    res.resolve(pa.s, pa.n, pb.s, pb.n);
                    res.for_each_group(
                        [&](const Piece* f, const Piece* e) { composite_under(c, z, merge_group(f, e, -1), f->z); });
                }
                for (int k = 0; k < 4; ++k) row[4 * col + k] = float(c[k]);
                if (zrow) zrow[col] = z;
            }
        }
    });
}

}  // namespace

void flatten_into(const DeepImage& d, Image& out) {
    flatten_with(out, [&](int x, int y) { return std::pair{pixel_of(d, x, y), Pixels{}}; });
}

void flatten_merge_into(const DeepImage& a, const DeepImage& b, Image& out) {
    require_same_display(a, b, "deep merge");
    flatten_with(out, [&](int x, int y) { return std::pair{pixel_of(a, x, y), pixel_of(b, x, y)}; });
}

Image flatten(const DeepImage& d) {
    Image out(d.display(), d.data(), Init::Uninitialized, true);
    flatten_into(d, out);
    return out;
}

Image flatten_merge(const DeepImage& a, const DeepImage& b, const Box& data) {
    require_same_display(a, b, "deep merge");
    Image out(a.display(), data.empty() ? hull(a.data(), b.data()) : data, Init::Uninitialized, true);
    flatten_merge_into(a, b, out);
    return out;
}

std::int64_t count_nonfinite(const DeepImage& d) {
    std::int64_t n = 0;
    for (const DeepSample& s : d.all_samples())
        for (int c = 0; c < 4; ++c) {
            std::uint32_t bits;
            std::memcpy(&bits, &s.r + c, 4);
            n += (bits & 0x7f800000u) == 0x7f800000u;  // exponent all ones: NaN or Inf
        }
    return n;
}

DeepImage deepen(const Image& x, float z) {
    return build(x.display(), x.data(), [&](int px, int py, Resolver&, std::vector<DeepSample>& out) {
        const float* p = x.pixel(px, py);
        if (p[0] == 0 && p[1] == 0 && p[2] == 0 && p[3] == 0) return;
        const float depth = x.has_depth() ? x.depth_row(py)[px - x.data().x0] : z;
        out.push_back({p[0], p[1], p[2], p[3], depth, depth});
    });
}

}  // namespace comp

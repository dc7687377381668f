// comp::raster — texture construction and sampling (OpenGL 1.x section 3.8 in spirit).
#include "raster/texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "comp/error.h"
#include "comp/files.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "raster/lanes.h"
#include "raster/scene_limits.h"

// The batch's vector types (lanes.h) live only inside inlined code; GCC reports their ABI
// note at the end of the file, so it is silenced for the whole file.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace comp::raster {

namespace {

// A w x h level 0 and its mipmaps (a third more) in float RGBA, checked against the budget
// before the first of them is allocated.
void reserve_texture(std::int64_t w, std::int64_t h, const std::string& what) {
    reserve_memory(std::size_t(w * h) * 4 * sizeof(float) / 3 * 4, what);
}

}  // namespace

MipLevel make_checker(int size, int checks, Vec4 a, Vec4 b) {
    reserve_texture(size, size, "a " + std::to_string(size) + " x " + std::to_string(size) + " checker texture");
    MipLevel l;
    l.width = l.height = size;
    l.rgba.resize(std::size_t(size) * size * 4);
    Vec4 pa{a.x * a.w, a.y * a.w, a.z * a.w, a.w}, pb{b.x * b.w, b.y * b.w, b.z * b.w, b.w};
    for (int t = 0; t < size; ++t)
        for (int s = 0; s < size; ++s) {
            // Which square the texel centre lies in; squares alternate like a chess board.
            int cs = int((s + 0.5) * checks / size), ct = int((t + 0.5) * checks / size);
            const Vec4& c = ((cs + ct) & 1) ? pb : pa;
            float* p = l.rgba.data() + (std::size_t(t) * size + s) * 4;
            p[0] = c.x, p[1] = c.y, p[2] = c.z, p[3] = c.w;
        }
    return l;
}

MipLevel image_to_level(const comp::Image& image) {
    const Box& d = image.display();
    MipLevel l;
    l.width = d.width();
    l.height = d.height();
    l.rgba.resize(std::size_t(l.width) * l.height * 4);
    for (int t = 0; t < l.height; ++t) {
        int y = d.y1 - 1 - t;  // t = 0 is the bottom row of the picture
        for (int s = 0; s < l.width; ++s) {
            Pixel p = image.at(d.x0 + s, y);
            std::copy(p.begin(), p.end(), l.rgba.begin() + (std::size_t(t) * l.width + s) * 4);
        }
    }
    return l;
}

MipLevel load_texture_level(const std::string& path) {
    // comp::read opens the file itself (and looks at its first bytes for EXR's magic
    // number), so what it is is checked first: a FIFO would block it forever.
    require_regular_file(path, "texture");
    try {
        comp::Image image = comp::read(path);
        const Box& d = image.display();
        constexpr int max = limits::max_texture_side;
        if (d.width() > max || d.height() > max)
            throw IoError(path, "a texture of " + std::to_string(d.width()) + " x " + std::to_string(d.height()) +
                                    " texels; at most " + std::to_string(max) + " on a side");
        // Level 0 covers the display window, which a header can make far larger than the data.
        reserve_texture(d.width(), d.height(), "a texture of " + std::to_string(d.width()) + " x " +
                                                   std::to_string(d.height()) + " texels");
        return image_to_level(image);
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    }
}

std::vector<MipLevel> build_mipmaps(MipLevel base) {
    std::vector<MipLevel> levels;
    levels.push_back(std::move(base));
    while (levels.back().width > 1 || levels.back().height > 1) {
        const MipLevel& src = levels.back();
        MipLevel dst;
        dst.width = std::max(1, src.width / 2);
        dst.height = std::max(1, src.height / 2);
        dst.rgba.resize(std::size_t(dst.width) * dst.height * 4);
        // Each texel averages the 2x2 block above it (premultiplied, so alpha edges stay clean);
        // an odd last row or column folds into its neighbour by clamping.
        for (int t = 0; t < dst.height; ++t)
            for (int s = 0; s < dst.width; ++s)
                for (int c = 0; c < 4; ++c) {
                    float sum = 0;
                    for (int dt = 0; dt < 2; ++dt)
                        for (int ds = 0; ds < 2; ++ds) {
                            int ss = std::min(2 * s + ds, src.width - 1), tt = std::min(2 * t + dt, src.height - 1);
                            sum += src.texel(ss, tt)[c];
                        }
                    dst.rgba[(std::size_t(t) * dst.width + s) * 4 + c] = sum * 0.25f;
                }
        levels.push_back(std::move(dst));
    }
    return levels;
}

namespace {

// The texel index i along an axis of n texels after wrapping; -1 means "the border".
int wrap_index(int i, int n, Wrap w) {
    if (unsigned(i) < unsigned(n)) return i;  // inside: every mode keeps it (and skips the division)
    switch (w) {
        case Wrap::Repeat: {
            if ((n & (n - 1)) == 0) return i & (n - 1);  // a power of two: the same residue, no division
            int r = i % n;
            return r < 0 ? r + n : r;
        }
        case Wrap::ClampToEdge: return std::clamp(i, 0, n - 1);
        case Wrap::ClampToBorder: return (i < 0 || i >= n) ? -1 : i;
    }
    return 0;
}

// floor(x) as a texel index. NaN (a degenerate texture matrix, or coordinates overflowed
// to infinity) reads as 0 and anything past 2^30 texels as 2^30, where a float has no
// fraction left anyway, so the conversion to int is always defined.
int texel_floor(float x) {
    constexpr float lim = float(1 << 30);
    if (std::isnan(x)) return 0;
    // floor by truncation, one down where that rounded up (negative fractions): exact, and
    // without SSE4.1's roundss much cheaper than std::floor.
    float c = std::clamp(x, -lim, lim);
    int i = int(c);
    return i - (c < float(i));
}

Vec4 fetch(const Texture& tex, const MipLevel& l, int s, int t) {
    int ws = wrap_index(s, l.width, tex.wrap_s), wt = wrap_index(t, l.height, tex.wrap_t);
    if (ws < 0 || wt < 0) return tex.border;
    const float* p = l.texel(ws, wt);
    return {p[0], p[1], p[2], p[3]};
}

Vec4 lerp(const Vec4& a, const Vec4& b, float f) {
    return {a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f, a.z + (b.z - a.z) * f, a.w + (b.w - a.w) * f};
}

COMP_RASTER_HOT Vec4 sample_level(const Texture& tex, const MipLevel& l, float s, float t, bool linear) {
    // Texel (i, j) covers [i, i+1) x [j, j+1) in texel units; its centre is at i + 1/2.
    float u = s * float(l.width), v = t * float(l.height);
    if (!linear) return fetch(tex, l, texel_floor(u), texel_floor(v));
    float fu = u - 0.5f, fv = v - 0.5f;
    int i0 = texel_floor(fu), j0 = texel_floor(fv);
    float a = fu - float(i0), b = fv - float(j0);
    // The two columns and rows wrapped once each, not once per tap.
    int s0 = wrap_index(i0, l.width, tex.wrap_s), s1 = wrap_index(i0 + 1, l.width, tex.wrap_s);
    int t0 = wrap_index(j0, l.height, tex.wrap_t), t1 = wrap_index(j0 + 1, l.height, tex.wrap_t);
    auto at = [&](int ws, int wt) -> Vec4 {
        if (ws < 0 || wt < 0) return tex.border;
        const float* p = l.texel(ws, wt);
        return {p[0], p[1], p[2], p[3]};
    };
    Vec4 bottom = lerp(at(s0, t0), at(s1, t0), a);
    Vec4 top = lerp(at(s0, t1), at(s1, t1), a);
    return lerp(bottom, top, b);
}

// Which level or levels a fragment samples for its lambda, and how, as GL 1.x section 3.8.8
// chooses them: `second` >= 0 means a blend of two levels, weight f on the second.
struct LevelChoice {
    int first, second;
    float f;
    bool linear;
};

[[gnu::always_inline]] inline LevelChoice choose_levels(const Texture& tex, float lambda) {
    // lambda <= 0: a texel covers at least a pixel, magnification.
    if (lambda <= 0.f) return {0, -1, 0.f, tex.mag_filter == Filter::Linear};
    int last = int(tex.levels.size()) - 1;
    switch (tex.min_filter) {
        case Filter::Nearest: return {0, -1, 0.f, false};
        case Filter::Linear: return {0, -1, 0.f, true};
        case Filter::NearestMipmapNearest:
        case Filter::LinearMipmapNearest: {
            // The level nearest to lambda: d = ceil(lambda + 1/2) - 1, as the GL spec rounds.
            // (lambda is clamped first: it is +inf for an infinite footprint.)
            int lv = int(std::ceil(std::min(lambda, float(last)) + 0.5f)) - 1;
            return {std::max(lv, 0), -1, 0.f, tex.min_filter == Filter::LinearMipmapNearest};
        }
        case Filter::NearestMipmapLinear:
        case Filter::LinearMipmapLinear: {
            bool lin = tex.min_filter == Filter::LinearMipmapLinear;
            if (lambda >= float(last)) return {last, -1, 0.f, lin};
            int lv = int(std::floor(lambda));
            return {lv, lv + 1, lambda - float(lv), lin};
        }
    }
    return {0, -1, 0.f, false};
}

// texel_floor() lane by lane.
[[gnu::always_inline]] inline M8 texel_floor8(F8 x) {
    const F8 lim = splat(float(1 << 30));
    F8 c = select(x < -lim, -lim, select(lim < x, lim, x));  // std::clamp
    M8 i = __builtin_convertvector(c, M8);                   // truncation, as int(c)
    i += c < __builtin_convertvector(i, F8);                 // -1 where truncation rounded up
    return select(x != x, M8{}, i);                          // NaN reads as 0
}

[[gnu::always_inline]] inline F4 load4(const float* p) {
    F4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// Whether every lane's level repeats with a power-of-two side and its texel offsets fit an
// int: then wrapping is a mask, eight lanes at a time (wrap_index() gives the same).
[[gnu::always_inline]] inline bool masks_wrap(const Texture& tex, M8 w, M8 h) {
    if (tex.wrap_s != Wrap::Repeat || tex.wrap_t != Wrap::Repeat) return false;
    if (std::int64_t(tex.levels[0].width) * tex.levels[0].height > (std::int64_t(1) << 28)) return false;
    const M8 odd = (w & (w - 1)) | (h & (h - 1));
    for (int j = 0; j < lanes; ++j)
        if (odd[j]) return false;
    return true;
}

// sample_level(linear) for eight lanes, lane j on level lv[j] at (s[j], t[j]): the texel
// coordinates, floors, weights (and masked wraps) eight at a time, each lane's four taps
// blended four channels at a time.
[[gnu::always_inline]] inline void bilinear_batch(const Texture& tex, const int* lv, const float* s, const float* t,
                                                  F4* out) {
    M8 w, h;
    bool one_level = true;  // the usual case: the batch's lanes share a level
    for (int j = 1; j < lanes; ++j) one_level &= lv[j] == lv[0];
    if (one_level) {
        w = M8{} + tex.levels[std::size_t(lv[0])].width, h = M8{} + tex.levels[std::size_t(lv[0])].height;
    } else {
        for (int j = 0; j < lanes; ++j) {
            const MipLevel& l = tex.levels[std::size_t(lv[j])];
            w[j] = l.width, h[j] = l.height;
        }
    }
    const F8 fu = load8(s) * __builtin_convertvector(w, F8) - 0.5f, fv = load8(t) * __builtin_convertvector(h, F8) - 0.5f;
    const M8 i0 = texel_floor8(fu), j0 = texel_floor8(fv);
    const F8 a = fu - __builtin_convertvector(i0, F8), b = fv - __builtin_convertvector(j0, F8);
    auto blend = [&](int j, F4 t00, F4 t10, F4 t01, F4 t11) {
        const F4 bottom = t00 + (t10 - t00) * a[j], top = t01 + (t11 - t01) * a[j];
        out[j] = bottom + (top - bottom) * b[j];
    };
    if (masks_wrap(tex, w, h)) {
        const M8 s0 = i0 & (w - 1), s1 = (i0 + 1) & (w - 1);
        const M8 r0 = (j0 & (h - 1)) * w, r1 = ((j0 + 1) & (h - 1)) * w;
        const M8 o00 = (r0 + s0) * 4, o10 = (r0 + s1) * 4, o01 = (r1 + s0) * 4, o11 = (r1 + s1) * 4;
        const float* p0 = tex.levels[std::size_t(lv[0])].rgba.data();
        for (int j = 0; j < lanes; ++j) {
            const float* p = one_level ? p0 : tex.levels[std::size_t(lv[j])].rgba.data();
            blend(j, load4(p + o00[j]), load4(p + o10[j]), load4(p + o01[j]), load4(p + o11[j]));
        }
        return;
    }
    const F4 border = {tex.border.x, tex.border.y, tex.border.z, tex.border.w};
    for (int j = 0; j < lanes; ++j) {
        const MipLevel& l = tex.levels[std::size_t(lv[j])];
        int s0 = wrap_index(i0[j], l.width, tex.wrap_s), s1 = wrap_index(i0[j] + 1, l.width, tex.wrap_s);
        int t0 = wrap_index(j0[j], l.height, tex.wrap_t), t1 = wrap_index(j0[j] + 1, l.height, tex.wrap_t);
        auto at = [&](int ws, int wt) { return ws < 0 || wt < 0 ? border : load4(l.texel(ws, wt)); };
        blend(j, at(s0, t0), at(s1, t0), at(s0, t1), at(s1, t1));
    }
}

// texture_lod() for one fragment or eight, from the derivatives of s and t along x and y.
template <class F>
[[gnu::always_inline]] inline F lod(const Texture& tex, F dsdx, F dtdx, F dsdy, F dtdy) {
    const F w = broadcast<F>(float(tex.levels[0].width)), h = broadcast<F>(float(tex.levels[0].height));
    F rx = lane_hypot(dsdx * w, dtdx * h), ry = lane_hypot(dsdy * w, dtdy * h);
    F rho = lane_max(rx, ry);
    return select(rho > F{}, lane_log2(rho), broadcast<F>(-1e30f));
}
[[gnu::always_inline]] inline float lod(const Texture& tex, const TexDerivs& d) {
    return lod<float>(tex, d.dsdx, d.dtdx, d.dsdy, d.dtdy);
}

}  // namespace

float texture_lod(const Texture& tex, const TexDerivs& d) { return lod(tex, d); }

COMP_RASTER_HOT Vec4 sample_texture(const Texture& tex, float s, float t, const TexDerivs& d) {
    const LevelChoice c = choose_levels(tex, lod(tex, d));
    Vec4 r = sample_level(tex, tex.levels[std::size_t(c.first)], s, t, c.linear);
    if (c.second < 0) return r;
    return lerp(r, sample_level(tex, tex.levels[std::size_t(c.second)], s, t, c.linear), c.f);
}

COMP_RASTER_HOT void sample_texture_batch(const Texture& tex, const float* s, const float* t, const float (*deriv)[8],
                                          int n, float (*rgba)[8]) {
    const F8 lambda = lod<F8>(tex, load8(deriv[0]), load8(deriv[1]), load8(deriv[2]), load8(deriv[3]));
    LevelChoice c[lanes];
    bool linear = true, two = false;
    for (int j = 0; j < lanes; ++j) {
        c[j] = choose_levels(tex, lambda[j < n ? j : 0]);
        linear &= c[j].linear, two |= c[j].second >= 0;
    }
    if (!linear) {  // nearest lanes: one at a time
        for (int j = 0; j < n; ++j) {
            Vec4 r = sample_texture(tex, s[j], t[j], {deriv[0][j], deriv[1][j], deriv[2][j], deriv[3][j]});
            for (int k = 0; k < 4; ++k) rgba[k][j] = r[k];
        }
        return;
    }
    int lv[lanes];
    F4 first[lanes], second[lanes];
    for (int j = 0; j < lanes; ++j) lv[j] = c[j].first;
    bilinear_batch(tex, lv, s, t, first);
    if (two) {
        for (int j = 0; j < lanes; ++j) lv[j] = c[j].second >= 0 ? c[j].second : lv[j];
        bilinear_batch(tex, lv, s, t, second);
    }
    for (int j = 0; j < n; ++j) {
        // lerp() of the two levels, four channels at once.
        const F4 r = c[j].second < 0 ? first[j] : first[j] + (second[j] - first[j]) * c[j].f;
        for (int k = 0; k < 4; ++k) rgba[k][j] = r[k];
    }
}

}  // namespace comp::raster

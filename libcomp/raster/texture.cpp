// comp::raster — texture construction and sampling (OpenGL 1.x section 3.8 in spirit).
#include "raster/texture.h"

#include <algorithm>
#include <cmath>

#include "comp/error.h"
#include "comp/files.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "raster/scene_limits.h"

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

}  // namespace

float texture_lod(const Texture& tex, const TexDerivs& d) {
    float w = float(tex.levels[0].width), h = float(tex.levels[0].height);
    // hypot of floats in double, which cannot overflow or lose precision there, rounded once.
    auto hypot = [](float a, float b) { return float(std::sqrt(double(a) * double(a) + double(b) * double(b))); };
    float rx = hypot(d.dsdx * w, d.dtdx * h), ry = hypot(d.dsdy * w, d.dtdy * h);
    float rho = std::max(rx, ry);
    return rho > 0 ? std::log2(rho) : -1e30f;
}

COMP_RASTER_HOT Vec4 sample_texture(const Texture& tex, float s, float t, const TexDerivs& d) {
    float lambda = texture_lod(tex, d);
    // lambda <= 0: a texel covers at least a pixel, magnification.
    if (lambda <= 0.f) return sample_level(tex, tex.levels[0], s, t, tex.mag_filter == Filter::Linear);
    int last = int(tex.levels.size()) - 1;
    switch (tex.min_filter) {
        case Filter::Nearest: return sample_level(tex, tex.levels[0], s, t, false);
        case Filter::Linear: return sample_level(tex, tex.levels[0], s, t, true);
        case Filter::NearestMipmapNearest:
        case Filter::LinearMipmapNearest: {
            // The level nearest to lambda: d = ceil(lambda + 1/2) - 1, as the GL spec rounds.
            // (lambda is clamped first: it is +inf for an infinite footprint.)
            int lv = int(std::ceil(std::min(lambda, float(last)) + 0.5f)) - 1;
            return sample_level(tex, tex.levels[std::max(lv, 0)], s, t, tex.min_filter == Filter::LinearMipmapNearest);
        }
        case Filter::NearestMipmapLinear:
        case Filter::LinearMipmapLinear: {
            bool lin = tex.min_filter == Filter::LinearMipmapLinear;
            if (lambda >= float(last)) return sample_level(tex, tex.levels[last], s, t, lin);
            int lv = int(std::floor(lambda));
            float f = lambda - float(lv);
            return lerp(sample_level(tex, tex.levels[lv], s, t, lin), sample_level(tex, tex.levels[lv + 1], s, t, lin), f);
        }
    }
    return {};
}

}  // namespace comp::raster

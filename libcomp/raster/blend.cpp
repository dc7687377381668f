// comp::raster — OpenGL's blending: glBlendFuncSeparate's factors, glBlendColor,
// glBlendEquationSeparate's equations. result = eq(S * src, D * dst) per channel, where
// min and max ignore the factors. The Porter-Duff operators are the special cases
// (premultiplied source): over is (ONE, ONE_MINUS_SRC_ALPHA), under is
// (ONE_MINUS_DST_ALPHA, ONE), in is (DST_ALPHA, ZERO), out (ONE_MINUS_DST_ALPHA, ZERO),
// atop (DST_ALPHA, ONE_MINUS_SRC_ALPHA), xor (ONE_MINUS_DST_ALPHA, ONE_MINUS_SRC_ALPHA),
// plus (ONE, ONE).
#include <algorithm>

#include "raster/fragment_ops.h"

namespace comp::raster {

namespace {

// The factor for channel ch (0..2 colour, 3 alpha).
float factor(BlendFactor f, const Pixel& s, const Pixel& d, const Vec4& c, int ch) {
    switch (f) {
        case BlendFactor::Zero: return 0.f;
        case BlendFactor::One: return 1.f;
        case BlendFactor::SrcColor: return s[ch];
        case BlendFactor::OneMinusSrcColor: return 1.f - s[ch];
        case BlendFactor::DstColor: return d[ch];
        case BlendFactor::OneMinusDstColor: return 1.f - d[ch];
        case BlendFactor::SrcAlpha: return s[3];
        case BlendFactor::OneMinusSrcAlpha: return 1.f - s[3];
        case BlendFactor::DstAlpha: return d[3];
        case BlendFactor::OneMinusDstAlpha: return 1.f - d[3];
        case BlendFactor::ConstantColor: return c[ch];
        case BlendFactor::OneMinusConstantColor: return 1.f - c[ch];
        case BlendFactor::ConstantAlpha: return c[3];
        case BlendFactor::OneMinusConstantAlpha: return 1.f - c[3];
        case BlendFactor::SrcAlphaSaturate: return ch == 3 ? 1.f : std::min(s[3], 1.f - d[3]);
    }
    return 1.f;
}

float equation(BlendEquation e, float s, float d, float fs, float fd) {
    switch (e) {
        case BlendEquation::Add: return fs * s + fd * d;
        case BlendEquation::Subtract: return fs * s - fd * d;
        case BlendEquation::ReverseSubtract: return fd * d - fs * s;
        case BlendEquation::Min: return std::min(s, d);
        case BlendEquation::Max: return std::max(s, d);
    }
    return s;
}

}  // namespace

Pixel blend(const BlendState& b, const Pixel& src, const Pixel& dst) {
    Pixel r;
    for (int ch = 0; ch < 3; ++ch)
        r[std::size_t(ch)] = equation(b.eq_rgb, src[std::size_t(ch)], dst[std::size_t(ch)],
                                      factor(b.src_rgb, src, dst, b.color, ch), factor(b.dst_rgb, src, dst, b.color, ch));
    r[3] = equation(b.eq_alpha, src[3], dst[3], factor(b.src_alpha, src, dst, b.color, 3),
                    factor(b.dst_alpha, src, dst, b.color, 3));
    return r;
}

}  // namespace comp::raster

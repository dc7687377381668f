// comp::raster — lanes: the fragment stage's arithmetic written once, for one fragment
// (float, double) and for eight fragments at a time (F8, D8: GCC vector extensions, AVX2
// registers in the COMP_RASTER_HOT clones and SSE pairs in the portable ones). Each lane does
// the scalar code's IEEE operations in the same order (the build's -ffp-contract=off keeps
// FMA out), so a fragment shaded in a batch of eight has the bits it has shaded alone.
// Branches of the scalar formulas become selects: both sides are computed, one is kept.
#pragma once

#include <cmath>

#include "raster/math.h"

// Every function here is inlined into its caller: the vector types never cross a call, so
// GCC's note that passing them changes the ABI without AVX does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace comp::raster {

inline constexpr int lanes = 8;

typedef float F8 __attribute__((vector_size(32)));
typedef int M8 __attribute__((vector_size(32)));  // a lane mask: -1 true, 0 false
typedef double D4 __attribute__((vector_size(32)));

// Eight doubles as two halves of four (one AVX2 register each).
struct D8 {
    D4 lo, hi;
};

// ---- Per-type primitives: the scalar and the vector version of each -------------------

[[gnu::always_inline]] inline float select(bool m, float a, float b) { return m ? a : b; }
[[gnu::always_inline]] inline F8 select(M8 m, F8 a, F8 b) { return m ? a : b; }
[[gnu::always_inline]] inline M8 select(M8 m, M8 a, M8 b) { return m ? a : b; }

// std::max(a, b) and std::min(a, b), NaN included: (a < b) ? b : a and (b < a) ? b : a.
template <class F>
[[gnu::always_inline]] inline F lane_max(F a, F b) { return select(a < b, b, a); }

[[gnu::always_inline]] inline float lane_sqrt(float x) { return std::sqrt(x); }
typedef float F4 __attribute__((vector_size(16)));
typedef double D2 __attribute__((vector_size(16)));
// Square roots four floats or two doubles an instruction (SSE's, correctly rounded as
// std::sqrt is); elsewhere lane by lane.
[[gnu::always_inline]] inline F8 lane_sqrt(F8 x) {
#if defined(__SSE2__)
    F4 lo = __builtin_ia32_sqrtps(__builtin_shufflevector(x, x, 0, 1, 2, 3));
    F4 hi = __builtin_ia32_sqrtps(__builtin_shufflevector(x, x, 4, 5, 6, 7));
    return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7);
#else
    F8 r;
    for (int i = 0; i < lanes; ++i) r[i] = std::sqrt(x[i]);
    return r;
#endif
}
[[gnu::always_inline]] inline D4 lane_sqrt(D4 x) {
#if defined(__SSE2__)
    D2 lo = __builtin_ia32_sqrtpd(__builtin_shufflevector(x, x, 0, 1));
    D2 hi = __builtin_ia32_sqrtpd(__builtin_shufflevector(x, x, 2, 3));
    return __builtin_shufflevector(lo, hi, 0, 1, 2, 3);
#else
    D4 r;
    for (int i = 0; i < 4; ++i) r[i] = std::sqrt(x[i]);
    return r;
#endif
}

// hypot(a, b) of floats in double, which cannot overflow or lose precision there, rounded once.
[[gnu::always_inline]] inline float lane_hypot(float a, float b) {
    return float(std::sqrt(double(a) * double(a) + double(b) * double(b)));
}
[[gnu::always_inline]] inline F8 lane_hypot(F8 a, F8 b) {
    auto half = [](F4 x, F4 y) {
        D4 dx = __builtin_convertvector(x, D4), dy = __builtin_convertvector(y, D4);
        return __builtin_convertvector(lane_sqrt(dx * dx + dy * dy), F4);
    };
    F4 lo = half(__builtin_shufflevector(a, a, 0, 1, 2, 3), __builtin_shufflevector(b, b, 0, 1, 2, 3));
    F4 hi = half(__builtin_shufflevector(a, a, 4, 5, 6, 7), __builtin_shufflevector(b, b, 4, 5, 6, 7));
    return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7);
}

[[gnu::always_inline]] inline float lane_log2(float x) { return std::log2(x); }
[[gnu::always_inline]] inline F8 lane_log2(F8 x) {
    F8 r;
    for (int i = 0; i < lanes; ++i) r[i] = std::log2(x[i]);
    return r;
}

[[gnu::always_inline]] inline float lane_exp(float x) { return std::exp(x); }
[[gnu::always_inline]] inline F8 lane_exp(F8 x) {
    F8 r;
    for (int i = 0; i < lanes; ++i) r[i] = std::exp(x[i]);
    return r;
}

[[gnu::always_inline]] inline F8 splat(float x) { return F8{} + x; }
[[gnu::always_inline]] inline F8 load8(const float* p) {
    F8 v;
    __builtin_memcpy(&v, p, sizeof v);
    return v;
}
template <class F>
[[gnu::always_inline]] inline F broadcast(float x) {
    if constexpr (sizeof(F) == sizeof(float)) return x;
    else return splat(x);
}

// x^y for x >= 0 and 0 <= y <= 128 (a specular or spot term), in double and rounded once,
// within a hair of half an ulp of the exact power, as std::pow is (nearly always the same
// float), and the same in every lane and for one fragment. An integer y by repeated
// squaring; any other as 2^(y log2 x): x = 2^e m with m in [sqrt(1/2), sqrt(2)),
// log2 m = 2 atanh(z) / ln 2 with z = (m - 1) / (m + 1), |z| < 0.172, summed to z^17; then
// 2^t = 2^n e^(f ln 2), n = round(t), |f ln 2| < 0.35, e^g summed to g^13 (the first terms
// left out are below 1e-14 of the sums). x = 0, infinite or NaN lanes take std::pow.
inline bool small_integer(float y) { return y >= 0 && y <= 128 && y == float(int(y)); }
inline double pow_int(double x, int n) {
    double r = 1, b = x;
    for (; n > 0; n >>= 1, b *= b)
        if (n & 1) r *= b;
    return r;
}
typedef long long L4 __attribute__((vector_size(32)));
template <class D, class L>
[[gnu::always_inline]] inline D pow_positive(D x, double y) {
    const double magic = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
    const L bits = (L)x;
    const L big = (L)((D)((bits & 0x000fffffffffffffLL) | 0x3ff0000000000000LL) > 1.4142135623730951);
    D m = (D)((bits & 0x000fffffffffffffLL) | 0x3ff0000000000000LL);  // in [1, 2)
    m = (D)((L)m - (big & 0x0010000000000000LL));                       // halved above sqrt(2)
    const L e = (bits >> 52) - 1023 - big;                              // big is -1 there
    const D z = (m - 1.0) / (m + 1.0), z2 = z * z;
    D p = D{} + 2.0 / 17;
    for (double c : {2.0 / 15, 2.0 / 13, 2.0 / 11, 2.0 / 9, 2.0 / 7, 2.0 / 5, 2.0 / 3, 2.0}) p = p * z2 + c;
    const D log2x = ((D)(e + 0x4338000000000000LL) - magic) + p * z * 1.4426950408889634;  // 1 / ln 2
    D t = y * log2x;
    t = t < -200.0 ? D{} - 200.0 : (t > 200.0 ? D{} + 200.0 : t);  // beyond, a float is 0 or inf
    const D n = (t + magic) - magic, g = (t - n) * 0.6931471805599453;
    D q = D{} + 1.0 / 6227020800;  // 1 / 13!
    for (double c : {1.0 / 479001600, 1.0 / 39916800, 1.0 / 3628800, 1.0 / 362880, 1.0 / 40320, 1.0 / 5040,
                     1.0 / 720, 1.0 / 120, 1.0 / 24, 1.0 / 6, 0.5, 1.0, 1.0})
        q = q * g + c;
    const L scale = ((L)(n + (magic + 1023)) - 0x4338000000000000LL) << 52;  // 2^n's bits
    return q * (D)scale;
}
[[gnu::always_inline]] inline float lane_pow(float x, float y) {
    if (small_integer(y)) return float(pow_int(double(x), int(y)));
    if (!(x > 0) || x == INFINITY || !(y > 0 && y <= 128)) return std::pow(x, y);
    typedef double D1 __attribute__((vector_size(8)));
    typedef long long L1 __attribute__((vector_size(8)));
    return float(pow_positive<D1, L1>(D1{double(x)}, double(y))[0]);
}
[[gnu::always_inline]] inline F8 lane_pow(F8 x, float y) {
    D4 lo = __builtin_convertvector(__builtin_shufflevector(x, x, 0, 1, 2, 3), D4);
    D4 hi = __builtin_convertvector(__builtin_shufflevector(x, x, 4, 5, 6, 7), D4);
    if (small_integer(y)) {
        D4 rl = D4{} + 1.0, rh = D4{} + 1.0;
        for (int n = int(y); n > 0; n >>= 1, lo *= lo, hi *= hi)
            if (n & 1) rl *= lo, rh *= hi;
        lo = rl, hi = rh;
    } else if (y > 0 && y <= 128) {
        lo = pow_positive<D4, L4>(lo, double(y)), hi = pow_positive<D4, L4>(hi, double(y));
    } else {
        F8 r;
        for (int i = 0; i < lanes; ++i) r[i] = std::pow(x[i], y);
        return r;
    }
    F8 r = __builtin_shufflevector(__builtin_convertvector(lo, F4), __builtin_convertvector(hi, F4), 0, 1, 2, 3, 4, 5,
                                   6, 7);
    if (!small_integer(y))
        for (int i = 0; i < lanes; ++i)
            if (!(x[i] > 0) || x[i] == INFINITY) r[i] = std::pow(x[i], y);
    return r;
}

// ---- Three-vectors of lanes ------------------------------------------------------------

template <class F>
struct V3 {
    F x, y, z;
};

template <class F>
[[gnu::always_inline]] inline V3<F> broadcast3(Vec3 v) {
    return {broadcast<F>(v.x), broadcast<F>(v.y), broadcast<F>(v.z)};
}
template <class F>
[[gnu::always_inline]] inline V3<F> operator+(const V3<F>& a, const V3<F>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class F>
[[gnu::always_inline]] inline V3<F> operator-(const V3<F>& a, const V3<F>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class F>
[[gnu::always_inline]] inline V3<F> operator-(const V3<F>& a) { return {-a.x, -a.y, -a.z}; }
template <class F>
[[gnu::always_inline]] inline V3<F> operator*(const V3<F>& a, F s) { return {a.x * s, a.y * s, a.z * s}; }
template <class F>
[[gnu::always_inline]] inline V3<F> operator*(F s, const V3<F>& a) { return a * s; }
template <class F>
[[gnu::always_inline]] inline V3<F> operator*(const V3<F>& a, const V3<F>& b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
template <class F>
[[gnu::always_inline]] inline F dot(const V3<F>& a, const V3<F>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class F>
[[gnu::always_inline]] inline F length(const V3<F>& a) { return lane_sqrt(dot(a, a)); }
template <class F, class M>
[[gnu::always_inline]] inline V3<F> select3(M m, const V3<F>& a, const V3<F>& b) {
    return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
// normalize() of math.h: a * (1 / |a|), or a itself where |a| is 0.
template <class F>
[[gnu::always_inline]] inline V3<F> normalize(const V3<F>& a) {
    F l = length(a);
    return select3(l > F{}, a * (broadcast<F>(1.f) / l), a);
}

}  // namespace comp::raster

#pragma GCC diagnostic pop

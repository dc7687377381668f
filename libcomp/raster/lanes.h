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

// x^y for x >= 0 (a specular or spot term). An integer y up to 128, as GL's shininess and
// spot exponents usually are, by repeated squaring in double, rounded once: within half an
// ulp and a hair of the exact power, as std::pow is (nearly always the same float). Other
// exponents: std::pow lane by lane.
inline bool small_integer(float y) { return y >= 0 && y <= 128 && y == float(int(y)); }
inline double pow_int(double x, int n) {
    double r = 1, b = x;
    for (; n > 0; n >>= 1, b *= b)
        if (n & 1) r *= b;
    return r;
}
[[gnu::always_inline]] inline float lane_pow(float x, float y) {
    return small_integer(y) ? float(pow_int(double(x), int(y))) : std::pow(x, y);
}
[[gnu::always_inline]] inline F8 lane_pow(F8 x, float y) {
    F8 r;
    if (small_integer(y)) {
        D4 lo = __builtin_convertvector(__builtin_shufflevector(x, x, 0, 1, 2, 3), D4);
        D4 hi = __builtin_convertvector(__builtin_shufflevector(x, x, 4, 5, 6, 7), D4);
        D4 rl = D4{} + 1.0, rh = D4{} + 1.0;
        for (int n = int(y); n > 0; n >>= 1, lo *= lo, hi *= hi)
            if (n & 1) rl *= lo, rh *= hi;
        auto fl = __builtin_convertvector(rl, F4);
        auto fh = __builtin_convertvector(rh, F4);
        return __builtin_shufflevector(fl, fh, 0, 1, 2, 3, 4, 5, 6, 7);
    }
    for (int i = 0; i < lanes; ++i) r[i] = std::pow(x[i], y);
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

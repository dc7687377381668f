// comp — the span kernels, written once and compiled once per instruction set
// (kernels_*.cpp) so that one portable binary runs AVX-512 or AVX2 code where the CPU has
// it. Every variant performs the same IEEE float operations in the same order (FMA
// contraction is off project-wide), so all of them give the same bits; only speed differs.
//
// Pixels are interleaved premultiplied RGBA. The vector body handles 64 bytes at a time
// (4 float pixels, 2 double pixels) using GCC/Clang vector extensions, broadcasting each
// pixel's alpha across its lanes with a shuffle; the scalar tail does the same arithmetic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "ops_table.h"

namespace comp::detail {

struct KernelSet {
    BinarySpanFn binary[binary_op_count];
    BinarySpanFnD binary_d[binary_op_count];
    void (*unary)(UnaryOp, float, const float*, float*, std::size_t);
    void (*unary_d)(UnaryOp, double, const double*, double*, std::size_t);
};

const KernelSet& kernels_default();
const KernelSet& kernels_avx2();
const KernelSet& kernels_avx512();

}  // namespace comp::detail

// The body below is included by each kernels_*.cpp inside its own namespace.
#ifdef COMP_KERNEL_BODY
namespace {

using comp::AlphaRule;
using comp::Factor;
using comp::detail::binary_table;

// Alpha is clamped to [0, 1] here, inside the factors, and only here: a `plus` can leave
// alpha above 1 (kept, never clamped in storage), and an unclamped 1 - a would then
// subtract the other image. NaN passes through (it propagates).
template <typename T>
inline T clamp01(T a) {
    return a < T(0) ? T(0) : (a > T(1) ? T(1) : a);
}

// One pixel, scalar: the reference arithmetic the vector body reproduces lane by lane.
// A zero factor drops its term; a factor of one is not multiplied.
template <Factor FA, Factor FB, AlphaRule AR, typename T>
inline void pixel_kernel(const T* a, const T* b, T* out) {
    T pa[4], pb[4];
    std::memcpy(pa, a, sizeof pa);
    std::memcpy(pb, b, sizeof pb);
    const T aA = clamp01(pa[3]), aB = clamp01(pb[3]);
    const T fa = FA == Factor::OtherAlpha ? aB : T(1) - aB;
    const T fb = FB == Factor::OtherAlpha ? aA : T(1) - aA;
    T o[4];
    for (int k = 0; k < 4; ++k) {
        const T ta = FA == Factor::One ? pa[k] : fa * pa[k];
        const T tb = FB == Factor::One ? pb[k] : fb * pb[k];
        o[k] = FA == Factor::Zero ? (FB == Factor::Zero ? T(0) : tb) : (FB == Factor::Zero ? ta : ta + tb);
    }
    if constexpr (AR == AlphaRule::KeepB) {
        if (pa[3] >= T(0) && pa[3] <= T(1)) o[3] = pb[3];
    } else if constexpr (AR == AlphaRule::KeepA) {
        if (pb[3] >= T(0) && pb[3] <= T(1)) o[3] = pa[3];
    }
    std::memcpy(out, o, sizeof o);
}

template <typename T>
struct Vec;
template <>
struct Vec<float> {
    typedef float V __attribute__((vector_size(64)));
    typedef int I __attribute__((vector_size(64)));
    static constexpr int pixels = 4;
    static constexpr I is_alpha = {0, 0, 0, -1, 0, 0, 0, -1, 0, 0, 0, -1, 0, 0, 0, -1};
    // Each pixel's alpha in all four of its lanes (GCC >= 12 and clang both have this builtin).
    static V alpha(V v) { return __builtin_shufflevector(v, v, 3, 3, 3, 3, 7, 7, 7, 7, 11, 11, 11, 11, 15, 15, 15, 15); }
};
template <>
struct Vec<double> {
    typedef double V __attribute__((vector_size(64)));
    typedef long long I __attribute__((vector_size(64)));
    static constexpr int pixels = 2;
    static constexpr I is_alpha = {0, 0, 0, -1, 0, 0, 0, -1};
    static V alpha(V v) { return __builtin_shufflevector(v, v, 3, 3, 3, 3, 7, 7, 7, 7); }
};

// Pixels to run one at a time before out + 4 * that is 64-byte aligned (0 when out is not
// pixel-aligned, which nothing makes). The executor places its slots at the same offset
// within a line as the inputs a span reads (numpy's arrays start 16 bytes into a line), so
// that after these few pixels every vector load and store of the body is line-aligned:
// one that straddles two lines costs both, about a fifth more time on the 4K chain.
template <typename T>
inline std::size_t pixels_to_line(const T* out, std::size_t n) {
    const auto at = reinterpret_cast<std::uintptr_t>(out);
    if (at % (4 * sizeof(T)) != 0) return 0;
    const std::size_t k = (std::uintptr_t(0) - at) % 64 / (4 * sizeof(T));
    return k < n ? k : n;
}

// A span: a few pixels one at a time up to a line boundary of out, the vector body over
// groups of pixels, then the scalar tail (the scalar and vector arithmetic give the same
// bits). Loads complete before stores, so out may alias a or b exactly (the evaluator
// works in place).
template <Factor FA, Factor FB, AlphaRule AR, typename T>
void span_kernel(const T* a, const T* b, T* out, std::size_t n) {
    using W = Vec<T>;
    using V = typename W::V;
    std::size_t i = 0;
    for (const std::size_t head = pixels_to_line(out, n); i < head; ++i)
        pixel_kernel<FA, FB, AR, T>(a + 4 * i, b + 4 * i, out + 4 * i);
    const V zero = {}, one = zero + T(1);
    for (; i + W::pixels <= n; i += W::pixels) {
        V pa, pb;
        std::memcpy(&pa, a + 4 * i, sizeof pa);
        std::memcpy(&pb, b + 4 * i, sizeof pb);
        const V rawA = W::alpha(pa), rawB = W::alpha(pb);
        const V aA = rawA < zero ? zero : (rawA > one ? one : rawA);
        const V aB = rawB < zero ? zero : (rawB > one ? one : rawB);
        const V fa = FA == Factor::OtherAlpha ? aB : one - aB;
        const V fb = FB == Factor::OtherAlpha ? aA : one - aA;
        const V ta = FA == Factor::One ? pa : fa * pa;
        const V tb = FB == Factor::One ? pb : fb * pb;
        V o = FA == Factor::Zero ? (FB == Factor::Zero ? zero : tb) : (FB == Factor::Zero ? ta : ta + tb);
        if constexpr (AR == AlphaRule::KeepB) {
            o = (W::is_alpha != 0) & (rawA >= zero) & (rawA <= one) ? pb : o;
        } else if constexpr (AR == AlphaRule::KeepA) {
            o = (W::is_alpha != 0) & (rawB >= zero) & (rawB <= one) ? pa : o;
        }
        std::memcpy(out + 4 * i, &o, sizeof o);
    }
    for (; i < n; ++i) pixel_kernel<FA, FB, AR, T>(a + 4 * i, b + 4 * i, out + 4 * i);
}

template <typename T, std::size_t... I>
constexpr auto make_binary(std::index_sequence<I...>) {
    using Fn = void (*)(const T*, const T*, T*, std::size_t);
    return std::array<Fn, sizeof...(I)>{
        &span_kernel<binary_table[I].fa, binary_table[I].fb, binary_table[I].alpha, T>...};
}

template <typename T>
void unary_kernel(comp::UnaryOp op, T p, const T* a, T* out, std::size_t n) {
    const comp::UnaryOpInfo& u = comp::detail::unary_table[std::size_t(op)];
    const T pc = u.scales_colour ? p : T(1), pa = u.scales_alpha ? p : T(1);
    for (std::size_t i = 0; i < n; ++i) {  // a plain loop the compiler vectorizes
        out[4 * i + 0] = pc * a[4 * i + 0];
        out[4 * i + 1] = pc * a[4 * i + 1];
        out[4 * i + 2] = pc * a[4 * i + 2];
        out[4 * i + 3] = pa * a[4 * i + 3];
    }
}

const comp::detail::KernelSet& build_set() {
    static const comp::detail::KernelSet set = [] {
        comp::detail::KernelSet s{};
        const auto f = make_binary<float>(std::make_index_sequence<comp::binary_op_count>{});
        const auto d = make_binary<double>(std::make_index_sequence<comp::binary_op_count>{});
        for (int i = 0; i < comp::binary_op_count; ++i) {
            s.binary[i] = f[std::size_t(i)];
            s.binary_d[i] = d[std::size_t(i)];
        }
        s.unary = &unary_kernel<float>;
        s.unary_d = &unary_kernel<double>;
        return s;
    }();
    return set;
}

}  // namespace
#endif

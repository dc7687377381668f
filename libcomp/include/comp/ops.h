// comp — the operator table. This file owns the Porter-Duff algebra.
//
// A pixel is (c, a) with c = a*C already multiplied. Every binary operator is a pair of
// factors, O = Fa*A + Fb*B (Porter & Duff 1984, table 1), with Fa in {0, 1, aB, 1-aB} and
// Fb in {0, 1, aA, 1-aA}; `plus` is the pair (1, 1). One row per operator below feeds the
// span kernels, the extent rule, the simplifier, the parser's keywords, --help and the docs.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

#include "comp/image.h"

namespace comp {

// A factor in terms of the *other* operand's alpha: for Fa, "other" is B; for Fb, it is A.
enum class Factor { Zero, One, OtherAlpha, OneMinusOtherAlpha };

enum class BinaryOp {
    Clear, Src, Dst, Over, DstOver, In, DstIn, Out, DstOut, Atop, DstAtop, Xor, Plus
};
inline constexpr int binary_op_count = 13;

// Operators whose result alpha is mathematically one operand's alpha: atop keeps B's
// (aB*aA + (1-aA)*aB = aB), dst-atop keeps A's. The kernels return that alpha exactly
// (when the other alpha is in [0, 1]) instead of its rounded sum.
enum class AlphaRule { Factors, KeepA, KeepB };

struct BinaryOpInfo {
    BinaryOp op;
    std::string_view name;     // function name in scripts and the API: "dst_over"
    std::string_view infix;    // infix keyword in scripts ("under"), empty if none
    std::string_view paper;    // Porter & Duff's name: "B over A", "A held out by B"
    Factor fa, fb;
    std::string_view formula;  // for --help and the docs
    AlphaRule alpha = AlphaRule::Factors;
};

// The table itself, indexed by BinaryOp.
const std::array<BinaryOpInfo, binary_op_count>& binary_ops();
const BinaryOpInfo& info(BinaryOp op);
// Looks an operator up by function name or infix keyword (also "held_out_by", "under").
std::optional<BinaryOp> find_binary_op(std::string_view name);

enum class UnaryOp { Darken, Dissolve, Opaque };
inline constexpr int unary_op_count = 3;

struct UnaryOpInfo {
    UnaryOp op;
    std::string_view name;        // "darken"
    std::string_view parameter;   // "phi"
    bool scales_colour;           // c' = p*c
    bool scales_alpha;            // a' = p*a
    std::string_view formula;
};
const std::array<UnaryOpInfo, unary_op_count>& unary_ops();
const UnaryOpInfo& info(UnaryOp op);
std::optional<UnaryOp> find_unary_op(std::string_view name);

// True when the factor is 1 where the other operand is absent (alpha 0): the operand then
// passes through unchanged. This one fact drives the simplifier (X over clear -> X) and the
// evaluator's handling of pixels outside the other operand's extent.
constexpr bool passes_alone(Factor f) {
    return f == Factor::One || f == Factor::OneMinusOtherAlpha;
}

// ---- The extent rule -------------------------------------------------------------------
// Outside its data window an image is (0,0,0,0). Operand A contributes nowhere if Fa = 0,
// only inside A∩B if Fa = aB, else everywhere inside A; likewise B. The result's extent is
// the hull of the contributions: `A in B` is the intersection, `A over B` the union,
// `clear` nothing. extent_rule reads it off the factors once; extent() computes with it and
// the reference (--list-operators, docs/language.md) prints it.
enum class ExtentRule { Nothing, A, B, Intersection, Union };
ExtentRule extent_rule(BinaryOp op);
// "nothing", "A", "B", "A∩B", "A∪B".
std::string_view to_string(ExtentRule rule);
Box extent(BinaryOp op, const Box& a, const Box& b);

// ---- Span kernels ----------------------------------------------------------------------
// n premultiplied RGBA pixels, interleaved. out may alias a or b. Both operands present
// at every pixel of the span (the evaluator handles absent operands by the extent rule).
using BinarySpanFn = void (*)(const float* a, const float* b, float* out, std::size_t n);
BinarySpanFn binary_span(BinaryOp op);
// The same in double precision (the float64 accumulation mode).
using BinarySpanFnD = void (*)(const double* a, const double* b, double* out, std::size_t n);
BinarySpanFnD binary_span_d(BinaryOp op);

void unary_span(UnaryOp op, float p, const float* a, float* out, std::size_t n);
void unary_span(UnaryOp op, double p, const double* a, double* out, std::size_t n);

}  // namespace comp

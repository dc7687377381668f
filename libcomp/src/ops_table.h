// comp — the operator table's rows, shared by ops.cpp and the per-ISA kernel files.
// Private to libcomp: the public view is comp::binary_ops() in ops.h.
#pragma once

#include <array>

#include "comp/ops.h"

namespace comp::detail {

using F = Factor;

// One row per operator: O = Fa*A + Fb*B (Porter & Duff 1984, table 1).
inline constexpr std::array<BinaryOpInfo, binary_op_count> binary_table{{
    {BinaryOp::Clear,   "clear",    "",      "clear",           F::Zero,               F::Zero,               "0"},
    {BinaryOp::Src,     "src",      "",      "A",               F::One,                F::Zero,               "A"},
    {BinaryOp::Dst,     "dst",      "",      "B",               F::Zero,               F::One,                "B"},
    {BinaryOp::Over,    "over",     "over",  "A over B",        F::One,                F::OneMinusOtherAlpha, "A + (1-aA)*B"},
    {BinaryOp::DstOver, "dst_over", "under", "B over A",        F::OneMinusOtherAlpha, F::One,                "(1-aB)*A + B"},
    {BinaryOp::In,      "in",       "in",    "A in B",          F::OtherAlpha,         F::Zero,               "aB*A"},
    {BinaryOp::DstIn,   "dst_in",   "",      "B in A",          F::Zero,               F::OtherAlpha,         "aA*B"},
    {BinaryOp::Out,     "out",      "out",   "A held out by B", F::OneMinusOtherAlpha, F::Zero,               "(1-aB)*A"},
    {BinaryOp::DstOut,  "dst_out",  "",      "B held out by A", F::Zero,               F::OneMinusOtherAlpha, "(1-aA)*B"},
    {BinaryOp::Atop,    "atop",     "atop",  "A atop B",        F::OtherAlpha,         F::OneMinusOtherAlpha, "aB*A + (1-aA)*B", AlphaRule::KeepB},
    {BinaryOp::DstAtop, "dst_atop", "",      "B atop A",        F::OneMinusOtherAlpha, F::OtherAlpha,         "(1-aB)*A + aA*B", AlphaRule::KeepA},
    {BinaryOp::Xor,     "xor",      "xor",   "A xor B",         F::OneMinusOtherAlpha, F::OneMinusOtherAlpha, "(1-aB)*A + (1-aA)*B"},
    {BinaryOp::Plus,    "plus",     "plus",  "A plus B",        F::One,                F::One,                "A + B"},
}};

inline constexpr std::array<UnaryOpInfo, unary_op_count> unary_table{{
    {UnaryOp::Darken,   "darken",   "phi",   true,  false, "(phi*c, a): scales colour, keeps alpha"},
    {UnaryOp::Dissolve, "dissolve", "sigma", true,  true,  "(sigma*c, sigma*a): fades the whole pixel"},
    {UnaryOp::Opaque,   "opaque",   "omega", false, true,  "(c, omega*a): scales alpha, keeps colour"},
}};

}  // namespace comp::detail

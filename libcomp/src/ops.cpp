// comp — the operator table and the span kernels it generates.
#include "comp/ops.h"

#include <algorithm>
#include <cstring>

namespace comp {
namespace {

using F = Factor;

// One row per operator: O = Fa*A + Fb*B (Porter & Duff 1984, table 1).
constexpr std::array<BinaryOpInfo, binary_op_count> binary_table{{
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

constexpr std::array<UnaryOpInfo, unary_op_count> unary_table{{
    {UnaryOp::Darken,   "darken",   "phi",   true,  false, "(phi*c, a): scales colour, keeps alpha"},
    {UnaryOp::Dissolve, "dissolve", "sigma", true,  true,  "(sigma*c, sigma*a): fades the whole pixel"},
    {UnaryOp::Opaque,   "opaque",   "omega", false, true,  "(c, omega*a): scales alpha, keeps colour"},
}};

static_assert([] {
    for (int i = 0; i < binary_op_count; ++i)
        if (int(binary_table[std::size_t(i)].op) != i) return false;
    return true;
}(), "binary_table rows must be in BinaryOp order");

// The kernel for one (Fa, Fb) pair. A zero factor drops its term entirely (so a NaN or Inf
// in an operand that does not contribute cannot leak into the result), and a factor of one
// is not multiplied (x*1 is exact anyway; this keeps the instruction count minimal).
// Each pixel is loaded before it is stored, so out may alias a or b.
template <Factor FA, Factor FB, AlphaRule AR, typename T>
void binary_kernel(const T* a, const T* b, T* out, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        T pa[4], pb[4];
        std::memcpy(pa, a + 4 * i, sizeof pa);
        std::memcpy(pb, b + 4 * i, sizeof pb);
        const T fa = factor_value<T>(FA, pb[3]);
        const T fb = factor_value<T>(FB, pa[3]);
        T o[4];
        for (int k = 0; k < 4; ++k) {
            T ta = FA == F::Zero ? T(0) : (FA == F::One ? pa[k] : fa * pa[k]);
            T tb = FB == F::Zero ? T(0) : (FB == F::One ? pb[k] : fb * pb[k]);
            o[k] = FA == F::Zero ? tb : (FB == F::Zero ? ta : ta + tb);
        }
        if constexpr (AR == AlphaRule::KeepB) {
            if (pa[3] >= T(0) && pa[3] <= T(1)) o[3] = pb[3];
        } else if constexpr (AR == AlphaRule::KeepA) {
            if (pb[3] >= T(0) && pb[3] <= T(1)) o[3] = pa[3];
        }
        std::memcpy(out + 4 * i, o, sizeof o);
    }
}

template <typename T, Factor FA, Factor FB, AlphaRule AR>
constexpr auto kernel_for() {
    return &binary_kernel<FA, FB, AR, T>;
}

// Instantiates the kernel of every row from the table itself.
template <typename T, std::size_t... I>
constexpr auto make_kernels(std::index_sequence<I...>) {
    using Fn = void (*)(const T*, const T*, T*, std::size_t);
    return std::array<Fn, sizeof...(I)>{
        kernel_for<T, binary_table[I].fa, binary_table[I].fb, binary_table[I].alpha>()...};
}

constexpr auto float_kernels = make_kernels<float>(std::make_index_sequence<binary_op_count>{});
constexpr auto double_kernels = make_kernels<double>(std::make_index_sequence<binary_op_count>{});

template <typename T>
void unary_kernel(UnaryOp op, T p, const T* a, T* out, std::size_t n) {
    const UnaryOpInfo& u = unary_table[std::size_t(op)];
    const T pc = u.scales_colour ? p : T(1), pa = u.scales_alpha ? p : T(1);
    // Branch-free inner loop: a factor of 1 multiplies exactly.
    for (std::size_t i = 0; i < n; ++i) {
        out[4 * i + 0] = pc * a[4 * i + 0];
        out[4 * i + 1] = pc * a[4 * i + 1];
        out[4 * i + 2] = pc * a[4 * i + 2];
        out[4 * i + 3] = pa * a[4 * i + 3];
    }
}

std::string normalized(std::string_view name) {
    std::string s(name);
    std::replace(s.begin(), s.end(), '-', '_');
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

}  // namespace

const std::array<BinaryOpInfo, binary_op_count>& binary_ops() { return binary_table; }
const BinaryOpInfo& info(BinaryOp op) { return binary_table.at(std::size_t(op)); }

std::optional<BinaryOp> find_binary_op(std::string_view name) {
    const std::string n = normalized(name);
    if (n == "held_out_by") return BinaryOp::Out;
    for (const auto& row : binary_table)
        if (n == row.name || (!row.infix.empty() && n == row.infix)) return row.op;
    return std::nullopt;
}

const std::array<UnaryOpInfo, unary_op_count>& unary_ops() { return unary_table; }
const UnaryOpInfo& info(UnaryOp op) { return unary_table.at(std::size_t(op)); }

std::optional<UnaryOp> find_unary_op(std::string_view name) {
    const std::string n = normalized(name);
    for (const auto& row : unary_table)
        if (n == row.name) return row.op;
    return std::nullopt;
}

Box contribution(Factor f, const Box& self, const Box& other) {
    switch (f) {
        case Factor::Zero: return Box{};
        case Factor::OtherAlpha: return intersect(self, other);
        case Factor::One:
        case Factor::OneMinusOtherAlpha: return self.empty() ? Box{} : self;
    }
    return Box{};
}

Box extent(BinaryOp op, const Box& a, const Box& b) {
    const BinaryOpInfo& row = info(op);
    return hull(contribution(row.fa, a, b), contribution(row.fb, b, a));
}

BinarySpanFn binary_span(BinaryOp op) { return float_kernels.at(std::size_t(op)); }
BinarySpanFnD binary_span_d(BinaryOp op) { return double_kernels.at(std::size_t(op)); }

void unary_span(UnaryOp op, float p, const float* a, float* out, std::size_t n) {
    unary_kernel<float>(op, p, a, out, n);
}
void unary_span(UnaryOp op, double p, const double* a, double* out, std::size_t n) {
    unary_kernel<double>(op, p, a, out, n);
}

}  // namespace comp

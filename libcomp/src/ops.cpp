// comp — the operator table and the span kernels it generates.
#include "comp/ops.h"

#include "kernels.h"
#include "ops_table.h"

#include <algorithm>
#include <cstring>

namespace comp {
namespace {

using detail::binary_table;
using detail::unary_table;

static_assert([] {
    for (int i = 0; i < binary_op_count; ++i)
        if (int(binary_table[std::size_t(i)].op) != i) return false;
    return true;
}(), "binary_table rows must be in BinaryOp order");

// The widest kernel set this CPU runs; all sets give identical bits (kernels.h).
const detail::KernelSet& kernels() {
    static const detail::KernelSet& set = [] () -> const detail::KernelSet& {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f")) return detail::kernels_avx512();
        if (__builtin_cpu_supports("avx2")) return detail::kernels_avx2();
        return detail::kernels_default();
    }();
    return set;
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

ExtentRule extent_rule(BinaryOp op) {
    // What an operand contributes, by its factor: nothing, the overlap A∩B, or all of itself.
    enum class Part { None, Overlap, Self };
    auto part = [](Factor f) {
        switch (f) {
            case Factor::Zero: return Part::None;
            case Factor::OtherAlpha: return Part::Overlap;
            case Factor::One:
            case Factor::OneMinusOtherAlpha: return Part::Self;
        }
        return Part::None;
    };
    const BinaryOpInfo& row = info(op);
    const Part a = part(row.fa), b = part(row.fb);
    if (a == Part::Self && b == Part::Self) return ExtentRule::Union;
    if (a == Part::Self) return ExtentRule::A;  // A ∪ (A∩B) = A
    if (b == Part::Self) return ExtentRule::B;
    if (a == Part::Overlap || b == Part::Overlap) return ExtentRule::Intersection;
    return ExtentRule::Nothing;
}

std::string_view to_string(ExtentRule rule) {
    switch (rule) {
        case ExtentRule::Nothing: return "nothing";
        case ExtentRule::A: return "A";
        case ExtentRule::B: return "B";
        case ExtentRule::Intersection: return "A∩B";
        case ExtentRule::Union: return "A∪B";
    }
    return "";
}

Box extent(BinaryOp op, const Box& a, const Box& b) {
    switch (extent_rule(op)) {
        case ExtentRule::Nothing: return Box{};
        case ExtentRule::A: return a.empty() ? Box{} : a;
        case ExtentRule::B: return b.empty() ? Box{} : b;
        case ExtentRule::Intersection: return intersect(a, b);
        case ExtentRule::Union: return hull(a, b);
    }
    return Box{};
}

BinarySpanFn binary_span(BinaryOp op) { return kernels().binary[std::size_t(op)]; }
BinarySpanFnD binary_span_d(BinaryOp op) { return kernels().binary_d[std::size_t(op)]; }

void unary_span(UnaryOp op, float p, const float* a, float* out, std::size_t n) { kernels().unary(op, p, a, out, n); }
void unary_span(UnaryOp op, double p, const double* a, double* out, std::size_t n) {
    kernels().unary_d(op, p, a, out, n);
}

}  // namespace comp

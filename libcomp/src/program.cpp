// comp — compiling a Graph into a Program (program.h), and printing it for -v.
//
// Compiling decides everything about how the evaluation runs before a pixel is touched:
// the order of the steps, which slot holds each intermediate (liveness), the chain of nodes
// that work in place in the output row, the store mode and the span length.
#include "program.h"

#include "ops_table.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

namespace comp::detail {
namespace {

bool computed(const Step& s) { return s.kind == NodeKind::Binary || s.kind == NodeKind::Unary; }

std::vector<Step> steps_of(const Graph& g, const std::vector<NodeId>& order) {
    std::vector<Step> steps;
    std::map<NodeId, int> index;
    for (NodeId id : order) {
        const GraphNode& n = node(g, id);
        Step s{n.kind, n.binary, n.unary, n.parameter, -1, -1, n.image, n.extent, -1};
        s.dx = n.dx;
        s.dy = n.dy;
        if (n.kind == NodeKind::Resample) {  // read like an input: its pixels are materialized
            s.kind = NodeKind::Input;
            s.image = materialized(g, id);
        } else {
            if (n.a >= 0) s.a = index.at(n.a);
            if (n.b >= 0) s.b = index.at(n.b);
        }
        index[id] = int(steps.size());
        steps.push_back(s);
    }
    return steps;
}

// Liveness: a slot is reused once its last reader has run. A node may take the slot of
// an operand it is the last reader of (the kernels work in place, pixel by pixel).
// inputs_need_slots: double mode (inputs are widened into slots). output_chain: the root
// works in the output row; otherwise the root has a slot too and the loop stores it to the
// output at the end of each span. Returns each step's last reader.
std::vector<int> assign_slots(Program& p, bool inputs_need_slots, bool output_chain) {
    const int n = int(p.steps.size());
    std::vector<int> last_use(std::size_t(n), -1);
    for (int i = 0; i < n; ++i)
        for (int o : {p.steps[std::size_t(i)].a, p.steps[std::size_t(i)].b})
            if (o >= 0) last_use[std::size_t(o)] = i;
    const std::vector<int> last_reader = last_use;
    std::vector<int> free_slots;
    for (int i = 0; i < n; ++i) {
        Step& s = p.steps[std::size_t(i)];
        for (int o : {s.a, s.b}) {
            if (o < 0) continue;
            Step& op = p.steps[std::size_t(o)];
            if (last_use[std::size_t(o)] == i && op.slot >= 0) {
                free_slots.push_back(op.slot);
                last_use[std::size_t(o)] = -2;  // freed once even when both operands are it
            }
        }
        const bool root = i == n - 1;
        const bool needs = computed(s) || (s.kind == NodeKind::Input && inputs_need_slots);
        if (needs && !(root && output_chain)) {
            if (!free_slots.empty()) {
                s.slot = free_slots.back();
                free_slots.pop_back();
            } else {
                s.slot = p.slots++;
            }
        }
    }
    return last_reader;
}

// In float mode the output row is one more buffer: the root writes there, and so does
// the chain of operands below it that each die at their reader, in place. For
// `S64 over (... (S1 over Plate))` the plate is copied into the output once and every
// sprite is composited where it lies, instead of the plate passing through a slot per
// node. No other node writes the output row, so a chain member's value stays intact
// until its reader (the next member) overwrites it.
void chain_into_output(Program& p, const std::vector<int>& last_reader) {
    const int n = int(p.steps.size());
    if (n == 0 || !computed(p.steps[std::size_t(n - 1)])) return;
    for (int cur = n - 1; cur >= 0;) {
        Step& s = p.steps[std::size_t(cur)];
        s.in_output = true;
        s.slot = -1;
        int next = -1;
        for (int o : {s.b, s.a})
            if (next < 0 && o >= 0 && computed(p.steps[std::size_t(o)]) && last_reader[std::size_t(o)] == cur)
                next = o;
        cur = next;
    }
}

// Long spans amortize the per-node, per-span bookkeeping (a DAG of 65 nodes over 256-pixel
// spans spent more time deciding presence than copying pixels); the slot budget keeps
// every intermediate of the span in L2.
int span_length(const Program& p, const EvalOptions& options) {
    if (options.span_pixels > 0) return options.span_pixels;
    const std::size_t value = p.precision == Precision::Float64 ? sizeof(double) : sizeof(float);
    return int(std::clamp<std::size_t>((std::size_t(192) << 10) / (std::size_t(std::max(p.slots, 1)) * 4 * value),
                                       256, 4096));
}

const char* store_text(const Program& p) {
    switch (p.store) {
        case Store::InPlace: return "in place";
        case Store::NonTemporal: return "non-temporal";
        case Store::Copy: return !p.steps.empty() && p.steps.back().slot >= 0 ? "slot copy" : "copy";
    }
    return "";
}

}  // namespace

Program compile(const Graph& g, NodeId root, std::size_t output_pixels, const EvalOptions& options) {
    Program p;
    p.precision = options.precision;
    const bool wide = p.precision == Precision::Float64;
    // A large float output is written once and not read back soon: the root is stored to
    // it with non-temporal stores, which skip the read-for-ownership of every output line
    // (a third of the memory traffic of a copy). A band or small output stays in cache for
    // whoever reads it next (the EXR writer), so there the root works in place in it.
    const bool stream_output = !wide && output_pixels * sizeof(float) * 4 >= (std::size_t(32) << 20);
    const bool output_chain = !wide && !stream_output;
    p.steps = steps_of(g, g.schedule(root, false));
    const std::vector<int> last_reader = assign_slots(p, wide, output_chain);
    if (output_chain) chain_into_output(p, last_reader);
    p.span = span_length(p, options);
    p.store = stream_output ? Store::NonTemporal
              : !p.steps.empty() && p.steps.back().in_output ? Store::InPlace
                                                              : Store::Copy;
    return p;
}

namespace {

// What error_bound knows of a step's value: every stored value is within `error` of the
// exact one, and every exact value has magnitude at most `magnitude`; `in_range`: exact
// colours lie in [0, alpha], alphas in [0, 1].
struct ValueBound {
    double error = 0, magnitude = 0;
    bool in_range = true;
};

constexpr double unit_roundoff = 0x1p-24;  // float32's: |fl(x) - x| <= u |x|

// A term F * X of a binary operator. The factor is 1, or the other operand's alpha clamped
// to [0, 1] (clamping does not increase an error), or 1 minus that (one more rounding):
// |f'x' - fx| <= |f' - f| (|x| + e) + |f| e, plus the product's rounding.
ValueBound term(Factor f, const ValueBound& x, const ValueBound& other) {
    if (f == Factor::Zero) return {0, 0, true};
    if (f == Factor::One) return x;
    const double fe = other.error + (f == Factor::OneMinusOtherAlpha ? unit_roundoff : 0);
    const double m = x.magnitude + x.error;
    return {fe * m + x.error + unit_roundoff * (1 + fe) * m, x.magnitude, x.in_range};
}

double factor_at(Factor f, double other_alpha) {
    switch (f) {
        case Factor::Zero: return 0;
        case Factor::One: return 1;
        case Factor::OtherAlpha: return other_alpha;
        case Factor::OneMinusOtherAlpha: return 1 - other_alpha;
    }
    return 1;
}

// The largest alpha Fa aA + Fb aB reaches for aA, aB in [0, 1]: it is bilinear in them,
// so at a corner. Colours stay at or below it (c <= a in each operand).
double largest_alpha(const BinaryOpInfo& row) {
    double m = 0;
    for (double aA : {0.0, 1.0})
        for (double aB : {0.0, 1.0}) m = std::max(m, factor_at(row.fa, aB) * aA + factor_at(row.fb, aA) * aB);
    return m;
}

ValueBound binary_bound(const BinaryOpInfo& row, const ValueBound& a, const ValueBound& b) {
    const ValueBound ta = term(row.fa, a, b), tb = term(row.fb, b, a);
    ValueBound o;
    const bool both = row.fa != Factor::Zero && row.fb != Factor::Zero;
    o.in_range = a.in_range && b.in_range && largest_alpha(row) <= 1;
    o.magnitude = a.in_range && b.in_range ? largest_alpha(row) : ta.magnitude + tb.magnitude;
    o.error = ta.error + tb.error + (both ? unit_roundoff * (o.magnitude + ta.error + tb.error) : 0);
    return o;
}

ValueBound unary_bound(const UnaryOpInfo& u, float parameter, const ValueBound& a) {
    const double p = std::fabs(double(parameter));
    const double pc = u.scales_colour ? p : 1, pa = u.scales_alpha ? p : 1, s = std::max(pc, pa);
    return {s * a.error + unit_roundoff * s * (a.magnitude + a.error), s * a.magnitude,
            a.in_range && parameter >= 0 && pc <= pa && pa <= 1};
}

// What error_terms knows of a step's value (comp/stream.h's ErrorTerms: colour error
// r c + s a + t, alpha error rho a + ta, c and a the exact values); every value it is used
// for has its exact colours in [0, alpha] and alphas in [0, 1], and the stored ones are
// within these bounds of them. The derivation is docs/numerical-policy.md's.
struct Relative {
    double r = 0, s = 0, t = 0, rho = 0, ta = 0;
};

// The largest of Fa aA + Fb aB - aA aB over aA, aB in [0, 1] is >= 0 at every point when it is
// at the corners (it is bilinear): then aA aB <= the result's alpha, and an error
// proportional to aA aB is proportional to that alpha too (over, in, atop; not out, xor).
bool product_below_alpha(const BinaryOpInfo& row) {
    for (double aA : {0.0, 1.0})
        for (double aB : {0.0, 1.0})
            if (factor_at(row.fa, aB) * aA + factor_at(row.fb, aA) * aB - aA * aB < 0) return false;
    return true;
}

// How a factor depends on the other operand's alpha: +1 (aY), -1 (1 - aY), 0 (0 or 1).
int slope(Factor f) { return f == Factor::OtherAlpha ? 1 : f == Factor::OneMinusOtherAlpha ? -1 : 0; }

// F(a) >= a for every a in [0, 1] (F = 1 or F = a).
bool at_least_alpha(Factor f) { return f == Factor::One || f == Factor::OtherAlpha; }

// O = Fa(aB) A + Fb(aA) B is multilinear in the stored values, so to first order its error is
// Fa dA + Fb dB + Fa' B dB_alpha... (docs/numerical-policy.md): each operand's alpha error dX
// enters through its own term and through the other's factor (clamping the factor's alpha
// to [0, 1] only shortens that step, by a fraction lambda in [0, 1]). The alpha group of X,
// (F_X(aY) - lambda F_Y' aY) dX: its coefficient times aX is at most F_X aX (a term of the
// result's alpha: the errors' largest relative part is kept, not their sum) when F_Y' = 0 or
// F_X(a) >= a; at most the result's alpha when F_Y' = +1 or aX aY <= it (below); else at
// most 1 (absolute). A colour's alpha group is |dX| F_Y' cY <= (rho_X aX + ta_X) aY.
std::optional<Relative> binary_relative(const BinaryOpInfo& row, const Relative& a, const Relative& b) {
    if (largest_alpha(row) > 1) return std::nullopt;  // plus: alpha may pass 1
    const bool below = product_below_alpha(row);
    const double u = unit_roundoff;
    const Factor f[2] = {row.fa, row.fb};
    const Relative* x[2] = {&a, &b};
    Relative o;
    double rho_own = 0, worst = 0;
    for (int i = 0; i < 2; ++i) {
        const Relative& X = *x[i];
        const Factor own = f[i], other = f[1 - i];
        const int other_slope = slope(other);
        const bool present = own != Factor::Zero || other_slope != 0;
        if (!present) continue;
        // colour: the term's own error, then X's alpha through the other factor
        if (own != Factor::Zero) {
            o.r = std::max(o.r, X.r);
            o.s = std::max(o.s, X.s);
            o.t += X.t;
        }
        // alpha group
        double& rho_to = other_slope == 0 || at_least_alpha(own) ? rho_own : (other_slope > 0 || below ? o.rho : o.ta);
        if (&rho_to == &rho_own) rho_own = std::max(rho_own, X.rho);
        else rho_to += X.rho;
        o.ta += 2 * X.ta;  // the coefficient is at most F_X + aY <= 2
        if (other_slope != 0) {
            (other_slope > 0 || below ? o.s : o.t) += X.rho;
            o.t += X.ta;
        }
        worst = std::max({worst, X.r + X.s + X.t, X.rho + X.ta});
    }
    o.rho += rho_own;
    // Second order (an alpha error times another error: at most worst^2 each, four of them)
    // and the roundings: 1 - a, the products, the sum (u each, relative to the value they
    // round: u times the exact value, above, and u times its error, at most 2 worst a term).
    const double second = 4 * worst * worst + 3 * u * 4 * worst;
    o.r += 3 * u;
    o.rho += 3 * u;
    o.t += second;
    o.ta += second;
    if (row.alpha != AlphaRule::Factors) {  // the kept operand's alpha, or the sum's (both bounded)
        const Relative& kept = row.alpha == AlphaRule::KeepA ? a : b;
        o.rho = std::max(o.rho, kept.rho);
        o.ta = std::max(o.ta, kept.ta);
    }
    return o;
}

// (pc c, pa a) with 0 <= pc <= pa <= 1 stays in range; the parameter is the same float in the
// exact evaluation, so only the products' roundings are new.
std::optional<Relative> unary_relative(const UnaryOpInfo& op, float parameter, const Relative& x) {
    const double p = double(parameter), pc = op.scales_colour ? p : 1, pa = op.scales_alpha ? p : 1;
    if (!(0 <= pc && pc <= pa && pa <= 1)) return std::nullopt;
    const double u = unit_roundoff;
    Relative o;
    o.r = x.r + u;
    o.s = pa > 0 ? x.s * pc / pa : 0;  // pc s a = (pc / pa) s (pa a)
    o.t = pc * x.t + u * pc * (x.r + x.s + x.t);
    o.rho = x.rho + u;
    o.ta = pa * x.ta + u * pa * (x.rho + x.ta);
    return o;
}

}  // namespace

std::optional<ErrorTerms> error_terms(const Program& p, const std::vector<std::optional<ErrorTerms>>& input) {
    std::vector<Relative> v(p.steps.size());
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
        const Step& s = p.steps[i];
        std::optional<Relative> r = Relative{};
        switch (s.kind) {
            case NodeKind::Clear: break;
            case NodeKind::Resample:
            case NodeKind::Input: {
                const std::optional<ErrorTerms>& e = input.at(i);
                if (!e) return std::nullopt;
                r = Relative{e->colour_relative, e->colour_alpha, e->colour_absolute, e->alpha_relative, e->alpha_absolute};
                break;
            }
            case NodeKind::Unary:
                r = unary_relative(unary_table[std::size_t(s.unary)], s.parameter, v[std::size_t(s.a)]);
                break;
            case NodeKind::Binary:
                r = binary_relative(binary_table[std::size_t(s.binary)], v[std::size_t(s.a)], v[std::size_t(s.b)]);
                break;
        }
        if (!r) return std::nullopt;
        v[i] = *r;
    }
    if (v.empty()) return ErrorTerms{};
    // The bound's own arithmetic (a few dozen double operations on terms of one sign) errs
    // by far less than one part in 10^12; the margin covers it.
    const double m = 1 + 1e-9;
    const Relative& o = v.back();
    return ErrorTerms{o.r * m, o.s * m, o.t * m, o.rho * m, o.ta * m};
}

double error_bound(const Program& p, const std::vector<double>& input_error) {
    std::vector<ValueBound> v(p.steps.size());
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
        const Step& s = p.steps[i];
        switch (s.kind) {
            case NodeKind::Clear: break;
            case NodeKind::Resample:
            case NodeKind::Input:
                if (!(input_error.at(i) >= 0)) return std::numeric_limits<double>::infinity();
                v[i] = {input_error[i], 1, true};
                break;
            case NodeKind::Unary: v[i] = unary_bound(unary_table[std::size_t(s.unary)], s.parameter, v[std::size_t(s.a)]); break;
            case NodeKind::Binary:
                v[i] = binary_bound(binary_table[std::size_t(s.binary)], v[std::size_t(s.a)], v[std::size_t(s.b)]);
                break;
        }
    }
    return v.empty() ? 0 : v.back().error;
}

std::string describe(const Program& p, const std::vector<std::string>& labels) {
    std::ostringstream s;
    s << p.steps.size() << " steps, " << p.slots << (p.slots == 1 ? " slot" : " slots") << " of "
      << p.span << " pixels, store " << store_text(p) << ", "
      << (p.precision == Precision::Float64 ? "float64" : "float32") << "\n";
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
        const Step& st = p.steps[i];
        s << "  " << labels.at(i) << "  ";
        if (st.in_output)
            s << "in place in the output";
        else if (st.slot >= 0)
            s << (st.kind == NodeKind::Input ? "widened into slot " : "slot ") << st.slot;
        else if (st.kind == NodeKind::Input)
            s << "read in place";
        else
            s << "zero";
        s << "\n";
    }
    return s.str();
}

}  // namespace comp::detail

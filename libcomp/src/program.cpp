// comp — compiling a Graph into a Program (program.h), and printing it for -v.
//
// Compiling decides everything about how the evaluation runs before a pixel is touched:
// the order of the steps, which slot holds each intermediate (liveness), the chain of nodes
// that work in place in the output row, the store mode and the span length.
#include "program.h"

#include <algorithm>
#include <map>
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

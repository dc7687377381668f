// comp — building expression DAGs, and the tile loop that evaluates them.
//
// This file owns the tile loop. The result's extent is cut into row spans of at most
// EvalOptions::span_pixels pixels; for each span every node of the DAG runs in turn over
// that span, operands before users, with its value in a small per-thread slot buffer
// (inputs are read in place). A node's value on a span is defined only over its
// *presence*: its extent's slice of the span. Outside it the value is zero by the extent
// rule and is never stored or read. Where one operand is absent, the operator table says
// what happens (passes_alone): the other is copied or the pixel is zero. Because this
// depends only on extents, never on how the extent was cut into spans, evaluating a whole
// DAG at once and evaluating it one node at a time (materializing every intermediate at
// its extent) give the same bits.
#include "comp/graph.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <tuple>

#include "comp/error.h"

namespace comp {
namespace {

// The key under which identical nodes are shared.
using ShareKey = std::tuple<int, int, int, std::uint32_t, int, int, const Image*>;

ShareKey key_of(const Graph::Node& n) {
    std::uint32_t bits;
    std::memcpy(&bits, &n.parameter, sizeof bits);
    return {int(n.kind), int(n.binary), int(n.unary), bits, n.a, n.b, n.image};
}

// Half-open interval of x on one row.
struct Span {
    int x0 = 0, x1 = 0;
    bool empty() const { return x1 <= x0; }
    bool covers(int s0, int s1) const { return x0 <= s0 && s1 <= x1; }
};

Span row_slice(const Box& extent, int y, int cx0, int cx1) {
    if (y < extent.y0 || y >= extent.y1) return {};
    Span s{std::max(extent.x0, cx0), std::min(extent.x1, cx1)};
    return s.empty() ? Span{} : s;
}

// One node of the compiled program.
struct Step {
    Graph::Kind kind;
    BinaryOp binary;
    UnaryOp unary;
    float parameter;
    int a = -1, b = -1;          // operand step indices
    const Image* image = nullptr;
    Box extent;
    int slot = -1;               // scratch slot, -1: none (float input read in place, or root)
    bool in_output = false;      // writes straight into the output row (see compile)
};

struct Program {
    std::vector<Step> steps;     // operands before users; the root is last
    int slots = 0;
    bool stream_output = false;  // store the root to the output with non-temporal stores
};

// inputs_need_slots: double mode (inputs are widened into slots). output_chain: the root
// and its in-place chain work in the output row; otherwise the root has a slot too and
// the loop stores it to the output at the end of each span.
Program compile(const Graph& g, const std::vector<NodeId>& order, bool inputs_need_slots, bool output_chain) {
    Program p;
    std::map<NodeId, int> index;
    for (NodeId id : order) {
        const Graph::Node& n = g.node(id);
        Step s{n.kind, n.binary, n.unary, n.parameter, -1, -1, n.image, n.extent, -1};
        if (n.a >= 0) s.a = index.at(n.a);
        if (n.b >= 0) s.b = index.at(n.b);
        index[id] = int(p.steps.size());
        p.steps.push_back(s);
    }
    // Liveness: a slot is reused once its last reader has run. A node may take the slot of
    // an operand it is the last reader of (the kernels work in place, pixel by pixel).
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
        const bool needs = s.kind == Graph::Kind::Binary || s.kind == Graph::Kind::Unary ||
                           (s.kind == Graph::Kind::Input && inputs_need_slots);
        if (needs && !(root && output_chain)) {
            if (!free_slots.empty()) {
                s.slot = free_slots.back();
                free_slots.pop_back();
            } else {
                s.slot = p.slots++;
            }
        }
    }
    // In float mode the output row is one more buffer: the root writes there, and so does
    // the chain of operands below it that each die at their reader, in place. For
    // `S64 over (... (S1 over Plate))` the plate is copied into the output once and every
    // sprite is composited where it lies, instead of the plate passing through a slot per
    // node. No other node writes the output row, so a chain member's value stays intact
    // until its reader (the next member) overwrites it.
    auto computed = [&](int i) {
        const Graph::Kind k = p.steps[std::size_t(i)].kind;
        return k == Graph::Kind::Binary || k == Graph::Kind::Unary;
    };
    if (output_chain && n > 0 && computed(n - 1)) {
        for (int cur = n - 1; cur >= 0;) {
            Step& s = p.steps[std::size_t(cur)];
            s.in_output = true;
            s.slot = -1;
            int next = -1;
            for (int o : {s.b, s.a})
                if (next < 0 && o >= 0 && computed(o) && last_reader[std::size_t(o)] == cur) next = o;
            cur = next;
        }
    }
    return p;
}

template <typename T>
struct Kernels;
template <>
struct Kernels<float> {
    static BinarySpanFn binary(BinaryOp op) { return binary_span(op); }
};
template <>
struct Kernels<double> {
    static BinarySpanFnD binary(BinaryOp op) { return binary_span_d(op); }
};

template <typename T>
void copy_pixels(const T* from, T* to, int n) {
    if (from != to) std::memmove(to, from, std::size_t(n) * 4 * sizeof(T));
}
// Copies pixels with non-temporal stores (SSE2, in every x86-64): the destination lines
// are not read first and do not displace the caches. Pixels are 16 bytes and images are
// 64-byte aligned, so every store is aligned.
void stream_pixels(const float* from, float* to, int n) {
#if defined(__SSE2__)
    for (int i = 0; i < n; ++i) _mm_stream_ps(to + 4 * i, _mm_loadu_ps(from + 4 * i));
#else
    std::memcpy(to, from, std::size_t(n) * 16);
#endif
}

template <typename T>
void zero_pixels(T* to, int n) {
    std::memset(to, 0, std::size_t(n) * 4 * sizeof(T));
}

// A node's value on the current span: pixel x (inside `at`) is at ptr + (x - at.x0) * 4.
template <typename T>
struct Value {
    const T* ptr = nullptr;
    Span at;
};

// Evaluates a binary node over its presence `at`, writing to dst (pixel at.x0 first).
template <typename T>
void run_binary(const Step& s, const Value<T>& a, const Value<T>& b, Span at, T* dst) {
    const BinaryOpInfo& row = info(s.binary);
    const auto kernel = Kernels<T>::binary(s.binary);
    int cuts[6] = {at.x0, at.x1, a.at.x0, a.at.x1, b.at.x0, b.at.x1};
    std::sort(cuts, cuts + 6);
    for (int i = 0; i + 1 < 6; ++i) {
        const int s0 = std::max(cuts[i], at.x0), s1 = std::min(cuts[i + 1], at.x1);
        if (s1 <= s0) continue;
        const int len = s1 - s0;
        T* out = dst + std::size_t(s0 - at.x0) * 4;
        const bool in_a = !a.at.empty() && a.at.covers(s0, s1);
        const bool in_b = !b.at.empty() && b.at.covers(s0, s1);
        const T* pa = in_a ? a.ptr + std::size_t(s0 - a.at.x0) * 4 : nullptr;
        const T* pb = in_b ? b.ptr + std::size_t(s0 - b.at.x0) * 4 : nullptr;
        if (in_a && in_b)
            kernel(pa, pb, out, std::size_t(len));
        else if (in_a && passes_alone(row.fa))
            copy_pixels(pa, out, len);
        else if (in_b && passes_alone(row.fb))
            copy_pixels(pb, out, len);
        else
            zero_pixels(out, len);
    }
}

template <typename T>
void run_rows(const Program& p, const EvalOptions& options, Image& out) {
    const Box e = out.data();
    // Long spans amortize the per-node, per-span bookkeeping (a DAG of 65 nodes over 256-pixel
    // spans spent more time deciding presence than copying pixels); the slot budget keeps
    // every intermediate of the span in L2.
    const int span = options.span_pixels > 0
                         ? options.span_pixels
                         : int(std::clamp<std::size_t>((std::size_t(192) << 10) /
                                                           (std::size_t(std::max(p.slots, 1)) * 4 * sizeof(T)),
                                                       256, 4096));
    const std::size_t slot_floats = std::size_t(span) * 4;
    tbb::enumerable_thread_specific<std::vector<T>> scratch(
        [&] { return std::vector<T>(std::size_t(std::max(p.slots, 1)) * slot_floats); });
    const int rows = e.height();
    const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    const int grain = std::max(1, rows / std::max(1, threads * 16));

    tbb::parallel_for(tbb::blocked_range<int>(e.y0, e.y1, std::size_t(grain)), [&](const tbb::blocked_range<int>& r) {
        std::vector<T>& buf = scratch.local();
        std::vector<Value<T>> values(p.steps.size());
        const int last = int(p.steps.size()) - 1;
        for (int y = r.begin(); y != r.end(); ++y) {
            for (int cx0 = e.x0; cx0 < e.x1; cx0 += span) {
                const int cx1 = std::min(cx0 + span, e.x1);
                for (int i = 0; i <= last; ++i) {
                    const Step& s = p.steps[std::size_t(i)];
                    Value<T>& v = values[std::size_t(i)];
                    v.at = row_slice(s.extent, y, cx0, cx1);
                    if (v.at.empty()) continue;
                    // Where this node writes: its slot (indexed from cx0, so that a node
                    // working in place on an operand's slot lines up pixel for pixel), or
                    // the output row itself (the root and its in-place chain, float only).
                    T* dst;
                    if (s.slot >= 0)
                        dst = buf.data() + std::size_t(s.slot) * slot_floats + std::size_t(v.at.x0 - cx0) * 4;
                    else if (s.in_output)
                        dst = reinterpret_cast<T*>(out.pixel(v.at.x0, y));
                    else
                        dst = nullptr;
                    switch (s.kind) {
                        case Graph::Kind::Clear: break;
                        case Graph::Kind::Input: {
                            const float* src = s.image->pixel(v.at.x0, y);
                            if constexpr (std::is_same_v<T, float>) {
                                v.ptr = src;
                            } else {
                                for (int k = 0; k < (v.at.x1 - v.at.x0) * 4; ++k) dst[k] = T(src[k]);
                                v.ptr = dst;
                            }
                            break;
                        }
                        case Graph::Kind::Unary: {
                            const Value<T>& a = values[std::size_t(s.a)];
                            unary_span(s.unary, T(s.parameter), a.ptr, dst, std::size_t(v.at.x1 - v.at.x0));
                            v.ptr = dst;
                            break;
                        }
                        case Graph::Kind::Binary:
                            run_binary<T>(s, values[std::size_t(s.a)], values[std::size_t(s.b)], v.at, dst);
                            v.ptr = dst;
                            break;
                    }
                }
                // The root's value becomes the output pixels (float roots wrote in place);
                // the part of the span outside the root's extent is zero.
                const Value<T>& root = values[std::size_t(last)];
                const Span at = row_slice(e, y, cx0, cx1);
                if (root.at.empty()) {
                    zero_pixels(out.pixel(at.x0, y), at.x1 - at.x0);
                    continue;
                }
                zero_pixels(out.pixel(at.x0, y), root.at.x0 - at.x0);
                zero_pixels(out.pixel(root.at.x1, y), at.x1 - root.at.x1);
                float* o = out.pixel(root.at.x0, y);
                const int n = root.at.x1 - root.at.x0;
                if constexpr (std::is_same_v<T, float>) {
                    if (p.stream_output)
                        stream_pixels(root.ptr, o, n);
                    else if (root.ptr != o)
                        copy_pixels(root.ptr, o, n);
                } else {
                    for (int k = 0; k < n * 4; ++k) o[k] = float(root.ptr[k]);
                }
            }
        }
#if defined(__SSE2__)
        if (p.stream_output) _mm_sfence();  // this task's streamed stores are visible when it ends
#endif
    });
}

}  // namespace

Graph::Graph(GraphOptions options) : options_(options) {}

NodeId Graph::find_shared(const Node& n) const {
    auto it = shared_.find(key_of(n));
    return it == shared_.end() ? -1 : it->second;
}

NodeId Graph::add(Node n) {
    if (options_.share) {
        if (NodeId found = find_shared(n); found >= 0) return found;
    }
    const NodeId id = NodeId(nodes_.size());
    if (options_.share) shared_.emplace(key_of(n), id);
    nodes_.push_back(std::move(n));
    return id;
}

NodeId Graph::clear() {
    Node n;
    n.kind = Kind::Clear;
    return add(std::move(n));
}

NodeId Graph::input(const Image& image, std::string name) { return input_band(image, image.data(), std::move(name)); }

NodeId Graph::input_band(const Image& band, const Box& data, std::string name) {
    const std::string label = name.empty() ? std::string("input ") + std::to_string(nodes_.size()) : "'" + name + "'";
    check_display(band.display(), label);
    if (options_.simplify && data.empty()) return clear();
    Node n;
    n.kind = Kind::Input;
    n.image = &band;
    n.name = std::move(name);
    n.extent = data;
    return add(std::move(n));
}

void Graph::check_display(const Box& display, const std::string& label) {
    if (!have_display_) {
        display_ = display;
        have_display_ = true;
        first_input_ = label;
    } else if (!(display == display_)) {
        throw Error("display windows differ: " + label + " has " + to_string(display) + " but " + first_input_ +
                    " has " + to_string(display_) + " (inputs to one composite must share a frame)");
    }
}

void Graph::check_id(NodeId id) const {
    if (id < 0 || std::size_t(id) >= nodes_.size()) throw Error("graph: no node " + std::to_string(id));
}

NodeId Graph::binary(BinaryOp op, NodeId a, NodeId b) {
    check_id(a);
    check_id(b);
    const BinaryOpInfo& row = info(op);
    const Box e = comp::extent(op, extent(a), extent(b));
    if (options_.simplify) {
        // Exact rewrites, all read off the table: an operand that is absent everywhere
        // leaves the other passing alone or nothing; src and dst are their operand.
        if (e.empty()) return clear();
        if (is_clear(a)) return passes_alone(row.fb) ? b : clear();
        if (is_clear(b)) return passes_alone(row.fa) ? a : clear();
        if (row.fa == Factor::One && row.fb == Factor::Zero) return a;
        if (row.fa == Factor::Zero && row.fb == Factor::One) return b;
    }
    Node n;
    n.kind = Kind::Binary;
    n.binary = op;
    n.a = a;
    n.b = b;
    n.extent = e;
    return add(std::move(n));
}

NodeId Graph::unary(UnaryOp op, NodeId a, float parameter) {
    check_id(a);
    if (!std::isfinite(parameter))
        throw Error(std::string(info(op).name) + ": " + std::string(info(op).parameter) + " must be finite");
    if (options_.simplify) {
        if (is_clear(a)) return a;            // every unary op maps (0,0) to (0,0)
        if (parameter == 1.f) return a;       // 1*x is exact
        if (op == UnaryOp::Dissolve && parameter == 0.f) return clear();
    }
    Node n;
    n.kind = Kind::Unary;
    n.unary = op;
    n.parameter = parameter;
    n.a = a;
    n.extent = extent(a);
    return add(std::move(n));
}

std::vector<NodeId> Graph::schedule(NodeId root) const {
    check_id(root);
    std::vector<NodeId> order;
    std::vector<char> state(nodes_.size(), 0);  // 0 new, 1 on stack, 2 done
    std::vector<NodeId> stack{root};
    while (!stack.empty()) {
        const NodeId id = stack.back();
        const Node& n = nodes_[std::size_t(id)];
        if (state[std::size_t(id)] == 0) {
            state[std::size_t(id)] = 1;
            for (NodeId o : {n.b, n.a})
                if (o >= 0 && state[std::size_t(o)] == 0) stack.push_back(o);
        } else {
            stack.pop_back();
            if (state[std::size_t(id)] == 1) {
                state[std::size_t(id)] = 2;
                order.push_back(id);
            }
        }
    }
    return order;
}

std::string Graph::describe(NodeId root) const {
    std::ostringstream s;
    for (NodeId id : schedule(root)) {
        const Node& n = nodes_[std::size_t(id)];
        s << "%" << id << " = ";
        switch (n.kind) {
            case Kind::Clear: s << "clear"; break;
            case Kind::Input: s << "input " << (n.name.empty() ? "(unnamed)" : n.name); break;
            case Kind::Binary: s << info(n.binary).name << "(%" << n.a << ", %" << n.b << ")"; break;
            case Kind::Unary: s << info(n.unary).name << "(%" << n.a << ", " << n.parameter << ")"; break;
        }
        s << "  extent " << to_string(n.extent) << "\n";
    }
    return s.str();
}

Image Graph::evaluate(NodeId root, const EvalOptions& options) const {
    check_id(root);
    Image out(display_, extent(root), Init::Uninitialized);
    evaluate_into(root, out, options);
    return out;
}

void Graph::evaluate_into(NodeId root, Image& out, const EvalOptions& options) const {
    check_id(root);
    if (out.empty()) return;
    const bool wide = options.precision == Precision::Float64;
    // A large float output is written once and not read back soon: the root is stored to
    // it with non-temporal stores, which skip the read-for-ownership of every output line
    // (a third of the memory traffic of a copy). A band or small output stays in cache for
    // whoever reads it next (the EXR writer), so there the root works in place in it.
    const bool stream_output = !wide && out.pixel_count() * sizeof(float) * 4 >= (std::size_t(32) << 20);
    Program p = compile(*this, schedule(root), wide, !wide && !stream_output);
    p.stream_output = stream_output;
    auto run = [&] {
        if (wide)
            run_rows<double>(p, options, out);
        else
            run_rows<float>(p, options, out);
    };
    if (options.threads > 0) {
        tbb::task_arena arena(options.threads);
        arena.execute(run);
    } else {
        run();
    }
}

}  // namespace comp

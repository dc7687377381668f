// comp — building expression DAGs: sharing, exact simplification, extents and the display
// check. How a DAG is evaluated (slots, spans, the tile loop) is the executor's: program.h.
#include "comp/graph.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <tuple>

#include "comp/error.h"
#include "comp/pass_through.h"
#include "graph_node.h"
#include "program.h"

namespace comp {

using detail::NodeKind;

namespace {

// The key under which identical nodes are shared: what a node computes, its frame, and for
// leaves (inputs, resamples) the extent and offset they are read at.
using ShareKey = std::tuple<int, int, int, std::uint32_t, int, int, const Image*, std::array<int, 13>>;

ShareKey key_of(const detail::GraphNode& n) {
    std::uint32_t bits;
    std::memcpy(&bits, &n.parameter, sizeof bits);
    const Box& f = n.frame;
    const Box& e = n.extent;
    return {int(n.kind), int(n.binary), int(n.unary), bits, n.a, n.b, n.image,
            {f.x0, f.y0, f.x1, f.y1, e.x0, e.y0, e.x1, e.y1, n.dx, n.dy, n.width, n.height, int(n.filter)}};
}

}  // namespace

Graph::Graph(GraphOptions options) : options_(options) {}
Graph::Graph(const Graph&) = default;
Graph::Graph(Graph&&) noexcept = default;
Graph& Graph::operator=(const Graph&) = default;
Graph& Graph::operator=(Graph&&) noexcept = default;
Graph::~Graph() = default;

const detail::GraphNode& detail::node(const Graph& g, NodeId id) { return g.nodes_.at(std::size_t(id)); }

std::size_t Graph::size() const { return nodes_.size(); }
const Box& Graph::extent(NodeId id) const { return nodes_.at(std::size_t(id)).extent; }
bool Graph::is_clear(NodeId id) const { return nodes_.at(std::size_t(id)).kind == NodeKind::Clear; }
bool Graph::is_input(NodeId id) const { return nodes_.at(std::size_t(id)).kind == NodeKind::Input; }
const Box& Graph::display(NodeId id) const { return nodes_.at(std::size_t(id)).frame; }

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

NodeId Graph::clear() { return clear_framed(Box{}); }

// A clear node keeps the frame of the expression it stands for (`A in B` of disjoint layers is
// nothing, in B's frame).
NodeId Graph::clear_framed(const Box& frame) {
    Node n;
    n.kind = NodeKind::Clear;
    n.frame = frame;
    return add(std::move(n));
}

// The same value in another frame: a simplification that returns an operand must not give
// the result that operand's frame (`X over clear` is X's pixels in the clear's frame).
NodeId Graph::with_frame(NodeId id, const Box& frame) {
    if (nodes_[std::size_t(id)].frame == frame) return id;
    Node n = nodes_[std::size_t(id)];
    n.frame = frame;
    return add(std::move(n));
}

NodeId Graph::input(const Image& image, std::string name) { return add_input(image, image.data(), std::move(name)); }

NodeId Graph::input_band(const Image& band, const Box& data, std::string name) {
    const NodeId id = add_input(band, data, std::move(name));
    if (is_input(id)) nodes_[std::size_t(id)].band = true;  // not in the key: one image is one kind
    return id;
}

NodeId Graph::input_pending(const Image& image, const Box& extent, std::string name) {
    return add_input(image, extent, std::move(name));
}

// Every kind of input is a pointer to the image that holds (or will hold) its pixels and the
// extent those pixels cover; its frame is image.display().
NodeId Graph::add_input(const Image& image, const Box& extent, std::string name) {
    note_display(image.display());
    if (options_.simplify && extent.empty()) return clear_framed(image.display());
    Node n;
    n.kind = NodeKind::Input;
    n.image = &image;
    n.name = std::move(name);
    n.extent = extent;
    n.frame = image.display();
    return add(std::move(n));
}

void Graph::note_display(const Box& display) {
    if (have_display_) return;
    display_ = display;
    have_display_ = true;
}

void Graph::check_id(NodeId id) const {
    if (id < 0 || std::size_t(id) >= nodes_.size()) throw Error("graph: no node " + std::to_string(id));
}

NodeId Graph::binary(BinaryOp op, NodeId a, NodeId b) {
    check_id(a);
    check_id(b);
    const BinaryOpInfo& row = info(op);
    const Box e = comp::extent(op, extent(a), extent(b));
    // The frame rule (graph.h): B's, as Nuke's Merge; A's when B has none (a bare clear()).
    const Box frame = display(b).empty() ? display(a) : display(b);
    if (options_.simplify) {
        // Exact rewrites, all read off the table: an operand that is absent everywhere
        // leaves the other passing alone or nothing; src and dst are their operand.
        if (e.empty()) return clear_framed(frame);
        if (is_clear(a)) return passes_alone(row.fb) ? with_frame(b, frame) : clear_framed(frame);
        if (is_clear(b)) return passes_alone(row.fa) ? with_frame(a, frame) : clear_framed(frame);
        if (row.fa == Factor::One && row.fb == Factor::Zero) return with_frame(a, frame);
        if (row.fa == Factor::Zero && row.fb == Factor::One) return b;
    }
    Node n;
    n.frame = frame;
    n.kind = NodeKind::Binary;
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
        if (op == UnaryOp::Dissolve && parameter == 0.f) return clear_framed(display(a));
    }
    Node n;
    n.frame = display(a);
    n.kind = NodeKind::Unary;
    n.unary = op;
    n.parameter = parameter;
    n.a = a;
    n.extent = extent(a);
    return add(std::move(n));
}

std::vector<NodeId> Graph::schedule(NodeId root) const { return schedule(root, true); }

// into_resamples: false for the fused program, which reads a resample's materialized image
// and never its operand.
std::vector<NodeId> Graph::schedule(NodeId root, bool into_resamples) const {
    check_id(root);
    std::vector<NodeId> order;
    std::vector<char> state(nodes_.size(), 0);  // 0 new, 1 on stack, 2 done
    std::vector<NodeId> stack{root};
    while (!stack.empty()) {
        const NodeId id = stack.back();
        const Node& n = nodes_[std::size_t(id)];
        if (state[std::size_t(id)] == 0) {
            state[std::size_t(id)] = 1;
            if (n.kind == NodeKind::Resample && !into_resamples) continue;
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

std::vector<const Image*> Graph::inputs_read(const std::vector<NodeId>& roots) const {
    std::vector<const Image*> images;
    for (NodeId root : roots)
        for (NodeId id : schedule(root)) {
            const Node& n = nodes_[std::size_t(id)];
            if (n.kind == NodeKind::Input && std::find(images.begin(), images.end(), n.image) == images.end())
                images.push_back(n.image);
        }
    return images;
}

NodeId Graph::substitute(NodeId root, const std::map<NodeId, const Image*>& values, Graph& into) const {
    std::map<NodeId, NodeId> copied;
    for (NodeId id : schedule(root)) {
        const Node& n = nodes_[std::size_t(id)];
        NodeId m = -1;
        if (auto v = values.find(id); v != values.end() && n.kind != NodeKind::Input) {
            m = into.input(*v->second, "saved %" + std::to_string(id));
        } else {
            switch (n.kind) {
                case NodeKind::Clear: m = into.clear_framed(n.frame); break;
                case NodeKind::Input: {
                    into.note_display(n.frame);
                    m = into.add(n);
                    break;
                }
                case NodeKind::Binary: m = into.binary(n.binary, copied.at(n.a), copied.at(n.b)); break;
                case NodeKind::Unary: m = into.unary(n.unary, copied.at(n.a), n.parameter); break;
                case NodeKind::Resample: {
                    Node r = n;
                    r.a = copied.at(n.a);
                    into.ensure_materialized();
                    m = into.add(std::move(r));
                    break;
                }
            }
        }
        copied[id] = m;
    }
    return copied.at(root);
}

// "%3 = over(%1, %2)": a node as describe() and describe_program() print it.
std::string Graph::node_text(NodeId id) const {
    const Node& n = nodes_[std::size_t(id)];
    std::ostringstream s;
    s << "%" << id << " = ";
    switch (n.kind) {
        case NodeKind::Clear: s << "clear"; break;
        case NodeKind::Input:
            s << "input " << (n.name.empty() ? "(unnamed)" : n.name);
            if (n.dx != 0 || n.dy != 0) s << " moved by (" << n.dx << ", " << n.dy << ")";
            break;
        case NodeKind::Resample:
            s << "resample(%" << n.a << ", " << n.width << "x" << n.height << ", " << resample_filter_name(n.filter)
              << ")";
            if (n.dx != 0 || n.dy != 0) s << " moved by (" << n.dx << ", " << n.dy << ")";
            break;
        case NodeKind::Binary: s << info(n.binary).name << "(%" << n.a << ", %" << n.b << ")"; break;
        case NodeKind::Unary: s << info(n.unary).name << "(%" << n.a << ", " << n.parameter << ")"; break;
    }
    return s.str();
}

std::string Graph::describe(NodeId root) const {
    std::ostringstream s;
    for (NodeId id : schedule(root)) {
        s << node_text(id) << "  extent " << to_string(extent(id));
        if (!(display(id) == display_)) s << "  frame " << to_string(display(id));
        s << "\n";
    }
    return s.str();
}

Image Graph::evaluate(NodeId root, const EvalOptions& options) const {
    check_id(root);
    // Z is carried, not composited: the pass-through input's (comp/pass_through.h).
    Image out(display(root), extent(root), Init::Uninitialized, carries_depth(*this, root));
    evaluate_into(root, out, options);
    return out;
}

void Graph::evaluate_into(NodeId root, Image& out, const EvalOptions& options) const {
    check_id(root);
    if (out.empty()) return;
    materialize(root);
    detail::execute(detail::compile(*this, root, out.pixel_count(), options), options, out);
    fill_depth(*this, root, out);
}

std::string Graph::describe_program(NodeId root, const Box& region, const EvalOptions& options) const {
    check_id(root);
    const detail::Program p = detail::compile(*this, root, std::size_t(region.area()), options);
    std::vector<std::string> labels;
    for (NodeId id : schedule(root, false)) labels.push_back(node_text(id));
    return "program for " + to_string(region) + ": " + detail::describe(p, labels);
}

}  // namespace comp

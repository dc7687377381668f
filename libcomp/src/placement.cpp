// comp — placement and framing in the Graph: translate, crop, reframe and resample.
//
// Every operator is pointwise and maps (0,0) to (0,0), so moving or clipping a result is the
// same as moving or clipping each of its inputs: translate and crop build the DAG under
// their operand again with its leaves (inputs and resamples) read at an offset and within a
// box. The fused pass then reads each input where it now lies; nothing is copied. A resample
// is the one operation that needs its operand's neighbours, so its operand is evaluated
// whole once, on first use, and the scaled image is read like an input.
#include <climits>
#include <map>
#include <mutex>

#include "comp/error.h"
#include "comp/graph.h"
#include "graph_node.h"
#include "resample.h"

namespace comp {

using detail::NodeKind;

std::string_view resample_filter_name(ResampleFilter f) {
    switch (f) {
        case ResampleFilter::Lanczos3: return "lanczos3";
        case ResampleFilter::Mitchell: return "mitchell";
    }
    return "?";
}

std::optional<ResampleFilter> find_resample_filter(std::string_view name) {
    for (ResampleFilter f : {ResampleFilter::Lanczos3, ResampleFilter::Mitchell})
        if (resample_filter_name(f) == name) return f;
    return std::nullopt;
}

// The scaled images, one per (operand, size, filter): a translated copy of a resample reads
// the same pixels.
struct Graph::Materialized {
    std::mutex mutex;
    std::map<std::tuple<NodeId, int, int, int>, std::unique_ptr<Image>> images;
};

namespace {

std::tuple<NodeId, int, int, int> materialized_key(const detail::GraphNode& n) {
    return {n.a, n.width, n.height, int(n.filter)};
}

int moved(int v, int d, const Box& b, int dx, int dy) {
    const std::int64_t m = std::int64_t(v) + d;
    if (m < INT_MIN || m > INT_MAX)
        throw Error("translate by (" + std::to_string(dx) + ", " + std::to_string(dy) + "): the data window " +
                    to_string(b) + " would leave the 32-bit range of a box");
    return int(m);
}

Box moved(const Box& b, int dx, int dy) {
    if (b.empty()) return b;
    return Box{moved(b.x0, dx, b, dx, dy), moved(b.y0, dy, b, dx, dy), moved(b.x1, dx, b, dx, dy),
               moved(b.y1, dy, b, dx, dy)};
}

constexpr Box everywhere{INT_MIN, INT_MIN, INT_MAX, INT_MAX};

}  // namespace

const Image* detail::materialized(const Graph& g, NodeId id) {
    const GraphNode& n = node(g, id);
    std::lock_guard<std::mutex> lock(g.materialized_->mutex);
    auto it = g.materialized_->images.find(materialized_key(n));
    return it == g.materialized_->images.end() ? nullptr : it->second.get();
}

NodeId Graph::translate(NodeId a, int dx, int dy) {
    check_id(a);
    if (dx == 0 && dy == 0) return a;
    return place(a, dx, dy, everywhere);
}

NodeId Graph::crop(NodeId a, const Box& box) {
    check_id(a);
    if (box.x1 < box.x0 || box.y1 < box.y0) throw Error("crop: the box " + to_string(box) + " is inverted");
    if (box.contains(extent(a)) && !box.empty()) return a;
    return place(a, 0, 0, box);
}

NodeId Graph::reframe(NodeId a, const Box& frame) {
    check_id(a);
    return with_frame(a, frame);
}

NodeId Graph::place(NodeId root, int dx, int dy, const Box& clip) {
    std::map<NodeId, NodeId> copied;
    for (NodeId id : schedule(root, false)) {
        const Node n = nodes_[std::size_t(id)];  // a copy: adding nodes may move nodes_
        NodeId m = -1;
        switch (n.kind) {
            case NodeKind::Clear: m = clear_framed(n.frame); break;
            case NodeKind::Input:
            case NodeKind::Resample: {
                Node leaf = n;
                leaf.extent = intersect(moved(n.extent, dx, dy), clip);
                leaf.dx = moved(n.dx, dx, n.extent, dx, dy);
                leaf.dy = moved(n.dy, dy, n.extent, dx, dy);
                m = options_.simplify && leaf.extent.empty() ? clear_framed(n.frame) : add(std::move(leaf));
                break;
            }
            case NodeKind::Binary: m = binary(n.binary, copied.at(n.a), copied.at(n.b)); break;
            case NodeKind::Unary: m = unary(n.unary, copied.at(n.a), n.parameter); break;
        }
        copied[id] = with_frame(m, n.frame);
    }
    return copied.at(root);
}

NodeId Graph::resample(NodeId a, int width, int height, ResampleFilter filter) {
    check_id(a);
    if (width <= 0 || height <= 0)
        throw Error("resample: the new frame " + std::to_string(width) + "x" + std::to_string(height) +
                    " must be at least 1x1");
    const Box frame{0, 0, width, height};
    if (display(a).empty()) throw Error("resample: the image has no frame to scale from");
    if (display(a) == frame) return a;  // the identity: every filter weighs the centre tap 1
    Node n;
    n.kind = NodeKind::Resample;
    n.a = a;
    n.width = width;
    n.height = height;
    n.filter = filter;
    n.frame = frame;
    n.extent = detail::resample_extent(extent(a), display(a), width, height, filter);
    if (options_.simplify && n.extent.empty()) return clear_framed(frame);
    ensure_materialized();
    return add(std::move(n));
}

void Graph::ensure_materialized() {
    if (!materialized_) materialized_ = std::make_shared<Materialized>();
}

// Evaluates every resample under root that has not been yet (operands first: evaluating an
// operand materializes the resamples below it).
void Graph::materialize(NodeId root) const {
    for (NodeId id : schedule(root, false)) {
        const Node& n = nodes_[std::size_t(id)];
        if (n.kind != NodeKind::Resample) continue;
        {
            std::lock_guard<std::mutex> lock(materialized_->mutex);
            if (materialized_->images.count(materialized_key(n))) continue;
        }
        for (NodeId below : schedule(n.a, true)) {
            const Node& in = nodes_[std::size_t(below)];
            if (in.kind == NodeKind::Input && in.band)
                throw Error("reformat with scaling reads its image whole, but '" + in.name +
                            "' is streamed band by band (read it whole: comp::read, Graph::input)");
        }
        auto scaled = std::make_unique<Image>(detail::resample_image(evaluate(n.a), n.width, n.height, n.filter));
        std::lock_guard<std::mutex> lock(materialized_->mutex);
        materialized_->images.emplace(materialized_key(n), std::move(scaled));
    }
}

Box Graph::read_region(NodeId root, const Image& image, const Box& region) const {
    Box read;
    for (NodeId id : schedule(root, false)) {
        const Node& n = nodes_[std::size_t(id)];
        if (n.kind != NodeKind::Input || n.image != &image) continue;
        const Box part = intersect(n.extent, region);
        if (!part.empty()) read = hull(read, moved(part, -n.dx, -n.dy));
    }
    return read;
}

}  // namespace comp

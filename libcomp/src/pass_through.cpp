// comp — which input a result passes through, and carrying its depth and other channels
// (comp/pass_through.h).
#include "comp/pass_through.h"

#include <algorithm>
#include <limits>

#include "comp/ops.h"
#include "graph_node.h"

namespace comp {

PassThrough pass_through(const Graph& graph, NodeId root) {
    PassThrough p;
    for (NodeId id = root; id >= 0;) {
        const detail::GraphNode& n = detail::node(graph, id);
        switch (n.kind) {
            case detail::NodeKind::Clear: return {};
            case detail::NodeKind::Input:
                p.input = n.image;
                p.dx = n.dx;
                p.dy = n.dy;
                p.present = n.extent;
                return p;
            case detail::NodeKind::Resample:  // scaled, still its operand's picture
                p.resampled = true;
                id = n.a;
                break;
            case detail::NodeKind::Unary: id = n.a; break;
            case detail::NodeKind::Binary: id = info(n.binary).fb == Factor::Zero ? n.a : n.b; break;
            default: return {};  // a kind added later keeps no input's rather than loop
        }
    }
    return {};
}

const Image* pass_through_input(const Graph& graph, NodeId root) { return pass_through(graph, root).input; }

bool carries_depth(const Graph& graph, NodeId root) {
    const PassThrough p = pass_through(graph, root);
    return p.input && p.input->has_depth() && !p.resampled;
}

void fill_depth(const Graph& graph, NodeId root, Image& out) {
    const Box& o = out.data();
    if (!out.has_depth() || o.empty()) return;
    constexpr float inf = std::numeric_limits<float>::infinity();
    const PassThrough p = pass_through(graph, root);
    const bool carried = p.input && p.input->has_depth() && !p.resampled;
    // Where the input is present and its (moved) data window holds a depth value.
    const Box d = p.input ? Box{p.input->data().x0 + p.dx, p.input->data().y0 + p.dy, p.input->data().x1 + p.dx,
                                p.input->data().y1 + p.dy}
                          : Box{};
    const Box from = carried ? intersect(intersect(p.present, d), o) : Box{};
    for (int y = o.y0; y < o.y1; ++y) {
        float* z = out.depth_row(y);
        std::fill_n(z, o.width(), inf);
        if (y < from.y0 || y >= from.y1) continue;
        std::copy_n(p.input->depth_row(y - p.dy) + (from.x0 - p.dx - p.input->data().x0), from.width(),
                    z + (from.x0 - o.x0));
    }
}

OtherChannels placed_channels(const PassThrough& p, const Image* input, const OtherChannels& of_input) {
    OtherChannels out;
    if (of_input.empty() || !input) return out;
    const std::string which = std::to_string(of_input.names.size()) + " other channel(s) of " + of_input.path;
    if (p.input != input) {
        out.dropped = which + ": the result passes through " + (p.input ? "another input" : "no input");
        return out;
    }
    if (p.resampled) {
        out.dropped = which + ": resampled colour, and the other channels are not resampled";
        return out;
    }
    out = of_input;
    out.dx += p.dx;
    out.dy += p.dy;
    out.present = intersect(p.present, Box{of_input.present.x0 + p.dx, of_input.present.y0 + p.dy,
                                          of_input.present.x1 + p.dx, of_input.present.y1 + p.dy});
    return out;
}

}  // namespace comp

// comp — what a Graph node holds: private to libcomp, shared by the builder (graph.cpp)
// and the executor (program.cpp), which reads the nodes under a root to compile them.
#pragma once

#include <string>

#include "comp/graph.h"

namespace comp::detail {

enum class NodeKind { Clear, Input, Binary, Unary };

struct GraphNode {
    NodeKind kind = NodeKind::Clear;
    BinaryOp binary = BinaryOp::Clear;
    UnaryOp unary = UnaryOp::Darken;
    float parameter = 0.f;
    NodeId a = -1, b = -1;        // operands
    const Image* image = nullptr; // NodeKind::Input
    std::string name;             // NodeKind::Input: for messages and -v
    Box extent;                   // where the value can be non-zero
};

// A node of g, read-only (a Graph's nodes are its own; this is the executor's view).
const GraphNode& node(const Graph& g, NodeId id);

}  // namespace comp::detail

// comp — what a Graph node holds: private to libcomp, shared by the builder (graph.cpp)
// and the executor (program.cpp), which reads the nodes under a root to compile them.
#pragma once

#include <string>

#include "comp/graph.h"

namespace comp::detail {

// Resample: a's value scaled to a new frame, materialized before the fused pass reads it
// like an input (placement.cpp).
enum class NodeKind { Clear, Input, Binary, Unary, Resample };

struct GraphNode {
    NodeKind kind = NodeKind::Clear;
    BinaryOp binary = BinaryOp::Clear;
    UnaryOp unary = UnaryOp::Darken;
    float parameter = 0.f;
    NodeId a = -1, b = -1;        // operands
    const Image* image = nullptr; // NodeKind::Input
    std::string name;             // NodeKind::Input: for messages and -v
    Box extent;                   // where the value can be non-zero
    Box frame;                    // the display window of the value (see graph.h)
    // Input and Resample: the value at (x, y) is the source's pixel (x - dx, y - dy).
    int dx = 0, dy = 0;
    bool band = false;            // Input: a band buffer (Graph::input_band), refilled per band
    // Resample: the new frame's size and the filter; the source is the materialized result.
    int width = 0, height = 0;
    ResampleFilter filter = ResampleFilter::Lanczos3;
};

// A node of g, read-only (a Graph's nodes are its own; this is the executor's view).
const GraphNode& node(const Graph& g, NodeId id);
// The resampled pixels of Resample node `id`, covering its extent before its offset
// (placement.cpp); evaluate_into materializes them before compiling. nullptr before that
// (a program compiled only to be described).
const Image* materialized(const Graph& g, NodeId id);

}  // namespace comp::detail

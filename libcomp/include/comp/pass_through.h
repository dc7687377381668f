// comp — which input a result passes through: the one whose metadata (comp/metadata.h) an
// output of the result keeps, by the rule Nuke's Merge follows for its B input.
#pragma once

#include "comp/graph.h"

namespace comp {

// The input whose metadata the value at `root` keeps, or nullptr (a render, or clear): an
// input is its own; a unary operator keeps its operand's; a binary operator keeps B's (the
// background, as Nuke's Merge keeps its B input's) unless B's factor is 0 — `A in B`,
// `A out B`, `src` — where the result is A's colour and A's is kept.
const Image* pass_through_input(const Graph& graph, NodeId root);

}  // namespace comp

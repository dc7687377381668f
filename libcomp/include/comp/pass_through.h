// comp — which input a result passes through, and what it keeps of it: the input's
// metadata (comp/metadata.h), its depth (Z) and its other channels (AOV layers,
// comp/io.h's OtherChannels), by the rule Nuke's Merge follows for its B input. The rule,
// for users, is docs/cli.md's "Channels, layers and metadata that pass through".
#pragma once

#include <string>

#include "comp/graph.h"
#include "comp/io.h"

namespace comp {

// The input a value passes through, and where that input's pixels lie in the value.
struct PassThrough {
    const Image* input = nullptr;  // nullptr: a render's planned pixels count; clear has none
    // The input node's placement (translate): its pixel (x, y) is the value's (x + dx, y + dy),
    // present only inside `present` (its extent after any crop), zero elsewhere.
    int dx = 0, dy = 0;
    Box present;
    // A resample lies on the way: the input's colour is filtered into a new frame, so its
    // depth and other channels no longer line up with the result (its metadata still holds).
    bool resampled = false;
};

// The input whose metadata, depth and other channels the value at `root` keeps: an input
// is its own; a unary operator, translate, crop, reframe and resample keep their operand's;
// a binary operator keeps B's (the background, as Nuke's Merge keeps its B input's) unless
// B's factor is 0 — `A in B`, `A out B`, `src` — where the result is A's colour and A's is
// kept. A clear result keeps nothing.
PassThrough pass_through(const Graph& graph, NodeId root);
// pass_through(graph, root).input.
const Image* pass_through_input(const Graph& graph, NodeId root);

// The depth (Z) the value at `root` carries: its pass-through input's, placed as that input
// is (+inf where it is absent); false when there is none to carry (no such input, it has no
// depth, or a resample lies between). Graph::evaluate gives the result a depth channel then.
bool carries_depth(const Graph& graph, NodeId root);
// Fills out's depth over out.data() from the pass-through input's (out must have depth).
void fill_depth(const Graph& graph, NodeId root, Image& out);

// The other channels of `input` (its ReadReport::other_channels) placed where a value
// passing through `kept` (pass_through()) has them, when `kept` is that input; otherwise an
// empty set whose `dropped` says why, for the warning (resampled, or another input passes
// through). What WriteOptions::other_channels takes.
OtherChannels placed_channels(const PassThrough& kept, const Image* input, const OtherChannels& of_input);

}  // namespace comp

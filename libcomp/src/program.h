// comp — the executor: a Graph compiled into a program of steps and slots, and the tile
// loop that runs it.
//
// The Graph (graph.cpp) says what is computed; a Program says how one evaluate_into call
// computes it: the nodes under the root in order, which per-thread slot buffer holds each
// value on a span, which nodes work in place in the output row, how the root reaches the
// output, and how long the spans are. program.cpp compiles and prints it; executor.cpp runs it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "comp/graph.h"
#include "comp/stream.h"
#include "graph_node.h"

namespace comp::detail {

// One node of the compiled program.
struct Step {
    NodeKind kind;
    BinaryOp binary;
    UnaryOp unary;
    float parameter;
    int a = -1, b = -1;          // operand step indices
    const Image* image = nullptr;
    Box extent;
    int slot = -1;               // scratch slot, -1: none (float input read in place, or root)
    bool in_output = false;      // writes straight into the output row (see compile)
    int dx = 0, dy = 0;          // Input: the value at (x, y) is image pixel (x - dx, y - dy)
};

// How the root's value reaches the output row at the end of each span.
enum class Store {
    InPlace,      // the root and its in-place chain wrote the output row themselves
    NonTemporal,  // streamed from the root's slot (or input) with non-temporal stores
    Copy,         // copied from the root's slot or input; in float64, rounded to float
};

struct Program {
    std::vector<Step> steps;     // operands before users; the root is last
    int slots = 0;
    int span = 0;                // pixels per row span
    Precision precision = Precision::Float32;
    Store store = Store::Copy;
};

// The program evaluate_into(root, out) runs for an output of `output_pixels` pixels.
Program compile(const Graph& g, NodeId root, std::size_t output_pixels, const EvalOptions& options);
// The program as text: a line of its totals (steps, slots, span, store mode, precision), then
// one line a step, labels[i] naming step i.
std::string describe(const Program& p, const std::vector<std::string>& labels);
// Runs p over out.data(); every pixel of out is written.
void execute(const Program& p, const EvalOptions& options, Image& out);

// A bound on |float32 result - exact result| for every value of p's root, derived step by
// step from the operator table (docs/numerical-policy.md, "Correctly rounded 8-bit
// output"): input_error[i] bounds input step i's stored values against their exact ones,
// whose colours lie in [0, alpha] and alphas in [0, 1]. +inf when an input has no bound
// (input_error[i] < 0).
double error_bound(const Program& p, const std::vector<double>& input_error);

// A bound of the form ErrorTerms states (comp/stream.h) on the float32 result of p, for every
// value of its root, derived step by step from the operator table as error_bound is
// (docs/numerical-policy.md states the derivation): input[i] bounds input step i's stored
// values. Relative terms add up to the largest operand's, not to the sum, so the bound is far
// tighter on dark and transparent pixels than error_bound's. nullopt where the derivation
// does not hold: an input without a bound, a value that may leave [0, alpha] x [0, 1] (a
// `plus`, `opaque`, a negative or above-one parameter).
std::optional<ErrorTerms> error_terms(const Program& p, const std::vector<std::optional<ErrorTerms>>& input);

// The exact value of p's root at (x, y): p (compiled in Float64) run over that one pixel in
// double, input step i's pixels read through exact[i] (nullptr: the float widened), the
// result not rounded to float. `scratch` is reused from call to call.
void evaluate_exact_pixel(const Program& p, const std::vector<const ExactValues*>& exact, int x, int y,
                          std::vector<double>& scratch, double rgba[4]);
// The same for the pixels (xs[i], y), i < count, into rgba[4 i ..]: p run once over them as
// one compact span (each input's pixels gathered through exact[i], zero outside its extent,
// which is what the extent rule makes them), so its kernels run vectorized over the span.
// Gives the same doubles as evaluate_exact_pixel at each pixel.
void evaluate_exact_pixels(const Program& p, const std::vector<const ExactValues*>& exact, int y, const int* xs,
                           std::size_t count, std::vector<double>& scratch, double* rgba);

}  // namespace comp::detail

// The fused, tiled evaluator against one-operator-at-a-time evaluation, on random DAGs
// with hostile values, for every span width and thread count; and the builder's queries
// (pending inputs, the inputs a root reads, substitution of saved values, the printed program).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/graph.h"
#include "support/compare.h"
#include "support/images.h"

namespace {

using comp::BinaryOp;
using comp::Box;
using comp::Graph;
using comp::Image;
using comp::NodeId;
using comp::test::random_image;
using comp::test::same_bits;
using comp::test::solid_image;

// Hostile inputs: one channel in twenty is special. Values include NaN, Inf, denormals,
// alpha 0 and 1 and above 1, negative colour.
const comp::test::RandomPixels hostile{.hostile = 0.05f};

Box random_box(std::mt19937& rng, const Box& frame) {
    auto pick = [&](int lo, int hi) { return lo + int(rng() % unsigned(hi - lo + 1)); };
    const int x0 = pick(frame.x0, frame.x1 - 1), y0 = pick(frame.y0, frame.y1 - 1);
    return {x0, y0, pick(x0 + 1, frame.x1), pick(y0 + 1, frame.y1)};
}

// A random DAG over `inputs`, built twice in lockstep: as one Graph (fused), and eagerly,
// materializing every node with the composite.h calls.
struct RandomDag {
    Graph graph;
    NodeId root = -1;
    Image eager;
};

void build_random(std::mt19937& rng, const std::vector<Image>& inputs, int ops, RandomDag& dag) {
    std::vector<NodeId> ids;
    std::vector<Image> values;
    for (std::size_t i = 0; i < inputs.size(); ++i) {
        ids.push_back(dag.graph.input(inputs[i], "in" + std::to_string(i)));
        values.push_back(inputs[i]);
    }
    const float params[] = {0.f, 0.25f, 0.8f, 1.f, 1.7f};
    for (int k = 0; k < ops; ++k) {
        const std::size_t i = rng() % ids.size(), j = rng() % ids.size();  // reuse makes a DAG
        if (rng() % 4 == 0) {
            const auto op = comp::UnaryOp(rng() % comp::unary_op_count);
            const float p = params[rng() % 5];
            ids.push_back(dag.graph.unary(op, ids[i], p));
            values.push_back(comp::apply(op, values[i], p));
        } else {
            const auto op = BinaryOp(rng() % comp::binary_op_count);
            ids.push_back(dag.graph.binary(op, ids[i], ids[j]));
            values.push_back(comp::composite(op, values[i], values[j]));
        }
    }
    dag.root = ids.back();
    dag.eager = std::move(values.back());
}

TEST(FusedEvaluation, EqualsEagerBitForBitOnRandomDags) {
    std::mt19937 rng(42);
    const Box frame{0, 0, 97, 61};
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<Image> inputs;
        const int n = 1 + int(rng() % 5);
        for (int i = 0; i < n; ++i) inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
        RandomDag dag;
        build_random(rng, inputs, 1 + int(rng() % 12), dag);
        const Image fused = dag.graph.evaluate(dag.root);
        ASSERT_TRUE(same_bits(fused, dag.eager)) << "trial " << trial << "\n" << dag.graph.describe(dag.root);
    }
}

TEST(FusedEvaluation, SpanWidthAndThreadsDoNotChangeTheResult) {
    std::mt19937 rng(7);
    const Box frame{0, 0, 300, 40};
    std::vector<Image> inputs;
    for (int i = 0; i < 4; ++i) inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
    RandomDag dag;
    build_random(rng, inputs, 10, dag);
    const Image ref = dag.graph.evaluate(dag.root);
    for (int span : {1, 2, 3, 7, 64, 255, 256, 1000})
        for (int threads : {1, 2}) {
            comp::EvalOptions o;
            o.span_pixels = span;
            o.threads = threads;
            EXPECT_TRUE(same_bits(dag.graph.evaluate(dag.root, o), ref)) << "span " << span << " threads " << threads;
        }
}

// Inputs whose pixels start 16, 32 or 48 bytes into a cache line (as numpy's arrays do,
// wrapped by the Python module) move the slots with them, and the kernels run a few pixels
// one at a time before their line-aligned vector body: none of it may change a bit.
TEST(FusedEvaluation, InputsAtAnyOffsetWithinALineGiveTheSameBits) {
    std::mt19937 rng(5);
    for (const Box frame : {Box{0, 0, 97, 61}, Box{0, 0, 128, 40}}) {
        for (int trial = 0; trial < 40; ++trial) {
            const std::size_t offset_floats = 4 * (1 + rng() % 3);
            std::vector<Image> inputs, shifted;
            std::vector<std::vector<float>> storage;
            for (int i = 0; i < 4; ++i) {
                inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
                const std::size_t floats = inputs.back().pixel_count() * 4;
                storage.emplace_back(floats + 32);
                float* base = storage.back().data();
                float* at = base + (64 - reinterpret_cast<std::uintptr_t>(base) % 64) % 64 / 4 + offset_floats;
                std::memcpy(at, inputs.back().pixels(), floats * sizeof(float));
                shifted.push_back(Image::borrow(frame, inputs.back().data(), at, nullptr));
            }
            const int ops = 1 + int(rng() % 10);
            std::mt19937 replay = rng;
            RandomDag aligned, moved;
            build_random(rng, inputs, ops, aligned);
            build_random(replay, shifted, ops, moved);
            for (int span : {0, 7}) {
                comp::EvalOptions o;
                o.span_pixels = span;
                o.threads = 1;
                ASSERT_TRUE(same_bits(moved.graph.evaluate(moved.root, o), aligned.eager))
                    << "offset " << offset_floats * 4 << " bytes, span " << span << ", trial " << trial << "\n"
                    << moved.graph.describe(moved.root);
            }
            ASSERT_TRUE(same_bits(moved.eager, aligned.eager)) << "eager, trial " << trial;
        }
    }
}

TEST(FusedEvaluation, SharedSubexpressionsAreOneNode) {
    const Image A(8, 8), B(8, 8);
    Graph g;
    const NodeId a = g.input(A, "A"), b = g.input(B, "B");
    const NodeId d1 = g.unary(comp::UnaryOp::Darken, a, 0.8f), d2 = g.unary(comp::UnaryOp::Darken, a, 0.8f);
    EXPECT_EQ(d1, d2);
    EXPECT_EQ(g.binary(BinaryOp::Over, d1, b), g.binary(BinaryOp::Over, d2, b));
    EXPECT_NE(g.unary(comp::UnaryOp::Darken, a, 0.7f), d1);
}

TEST(Simplifier, ExactRewritesFromTheTable) {
    const Image A(16, 16), B(16, 16);
    Graph g;
    const NodeId a = g.input(A, "A"), b = g.input(B, "B"), c = g.clear();
    EXPECT_EQ(g.binary(BinaryOp::Over, a, c), a);
    EXPECT_EQ(g.binary(BinaryOp::Over, c, a), a);
    EXPECT_TRUE(g.is_clear(g.binary(BinaryOp::In, a, c)));
    EXPECT_TRUE(g.is_clear(g.binary(BinaryOp::In, c, a)));
    EXPECT_EQ(g.binary(BinaryOp::Out, a, c), a);
    EXPECT_TRUE(g.is_clear(g.binary(BinaryOp::Atop, a, c)));
    EXPECT_EQ(g.binary(BinaryOp::Atop, c, b), b);
    EXPECT_EQ(g.binary(BinaryOp::Src, a, b), a);
    EXPECT_EQ(g.binary(BinaryOp::Dst, a, b), b);
    EXPECT_TRUE(g.is_clear(g.binary(BinaryOp::Clear, a, b)));
    EXPECT_EQ(g.unary(comp::UnaryOp::Dissolve, a, 1.f), a);
    EXPECT_TRUE(g.is_clear(g.unary(comp::UnaryOp::Dissolve, a, 0.f)));
    EXPECT_EQ(g.unary(comp::UnaryOp::Darken, a, 1.f), a);
    // Disjoint windows: `in` has an empty extent, so it is clear without touching a pixel.
    const Image P(Box{0, 0, 16, 16}, Box{0, 0, 4, 4}), Q(Box{0, 0, 16, 16}, Box{8, 8, 16, 16});
    Graph h;
    EXPECT_TRUE(h.is_clear(h.binary(BinaryOp::In, h.input(P), h.input(Q))));
}

TEST(Precision, Float64ModeKeepsALongChainAccurate) {
    // 10,000 layers of alpha 0.001 over each other, front to back: the exact result is
    // colour = alpha = 1 - 0.999^10000 for layers of colour (c = a).
    const int layers = 10000;
    const Box frame{0, 0, 4, 1};
    const Image layer = solid_image(frame, frame, {0.001f, 0.0005f, 0.f, 0.001f});
    Graph g;
    NodeId acc = g.input(layer, "L");
    const NodeId l = acc;
    // Distinct nodes: over is not idempotent, but sharing would fold L over L over ... into
    // one chain anyway; build it as a left fold.
    for (int i = 1; i < layers; ++i) acc = g.binary(BinaryOp::Over, acc, l);
    const double a = double(0.001f);
    const double exact = 1.0 - std::pow(1.0 - a, layers);
    comp::EvalOptions wide;
    wide.precision = comp::Precision::Float64;
    const float f32 = g.evaluate(acc).at(0, 0)[3];
    const float f64 = g.evaluate(acc, wide).at(0, 0)[3];
    RecordProperty("chain_float32_error", std::to_string(std::fabs(f32 - exact)));
    RecordProperty("chain_float64_error", std::to_string(std::fabs(f64 - exact)));
    EXPECT_LT(std::fabs(f64 - exact), 1e-6) << "float64 accumulation";
    EXPECT_GT(std::fabs(f32 - exact), std::fabs(f64 - exact)) << "float32 should be measurably worse here";
}

}  // namespace

namespace {

TEST(FusedEvaluation, BandByBandEqualsWholeImage) {
    // Streaming: each input is supplied one band of rows at a time, the DAG runs on that
    // band only, and the bands put together equal the whole-image evaluation.
    std::mt19937 rng(11);
    const Box frame{0, 0, 70, 53};
    std::vector<Image> inputs;
    for (int i = 0; i < 3; ++i) inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
    auto build = [&](Graph& g, const std::vector<const Image*>& images, bool bands) {
        std::vector<NodeId> in;
        for (std::size_t i = 0; i < images.size(); ++i)
            in.push_back(bands ? g.input_band(*images[i], inputs[i].data()) : g.input(*images[i]));
        const NodeId d = g.unary(comp::UnaryOp::Darken, in[1], 0.8f);
        return g.binary(BinaryOp::Over, g.binary(BinaryOp::Plus, in[0], g.binary(BinaryOp::Out, in[2], in[1])), d);
    };
    Graph whole;
    const NodeId wr = build(whole, {&inputs[0], &inputs[1], &inputs[2]}, false);
    const Image ref = whole.evaluate(wr);

    std::vector<Image> bands(3);
    for (auto& b : bands) b = Image(frame, Box{});
    Graph g;
    const NodeId root = build(g, {&bands[0], &bands[1], &bands[2]}, true);
    ASSERT_EQ(g.extent(root), ref.data());
    const int band_rows = 8;
    Image out(frame, ref.data());
    for (int y0 = ref.data().y0; y0 < ref.data().y1; y0 += band_rows) {
        const int y1 = std::min(y0 + band_rows, ref.data().y1);
        for (std::size_t i = 0; i < 3; ++i) {
            const Box rows = comp::intersect(inputs[i].data(), Box{frame.x0, y0, frame.x1, y1});
            bands[i].reset_data_window(rows);
            for (int y = rows.y0; y < rows.y1; ++y)
                std::memcpy(bands[i].row(y), inputs[i].pixel(rows.x0, y), std::size_t(rows.width()) * 16);
        }
        Image band(frame, Box{ref.data().x0, y0, ref.data().x1, y1}, comp::Init::Uninitialized);
        g.evaluate_into(root, band);
        for (int y = y0; y < y1; ++y) std::memcpy(out.row(y), band.row(y), std::size_t(band.data().width()) * 16);
    }
    EXPECT_TRUE(same_bits(out, ref));
}

TEST(FusedEvaluation, RegionOfInterestOutsideTheExtentIsZero) {
    const Box frame{0, 0, 20, 20};
    const Image A = solid_image(frame, Box{5, 5, 10, 10}, {0.5f, 0.5f, 0.5f, 0.5f});
    Graph g;
    const NodeId r = g.unary(comp::UnaryOp::Darken, g.input(A), 0.5f);
    Image roi(frame, frame, comp::Init::Uninitialized);
    g.evaluate_into(r, roi);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 20; ++x) {
            const float want = A.data().contains(x, y) ? 0.25f : 0.f;
            ASSERT_EQ(roi.at(x, y)[0], want) << x << "," << y;
            ASSERT_EQ(roi.at(x, y)[3], A.data().contains(x, y) ? 0.5f : 0.f);
        }
}

}  // namespace

namespace {

TEST(FusedEvaluation, LargeOutputsStreamedToMemoryEqualBandedEvaluation) {
    // Outputs of 32 MiB and more are stored with non-temporal stores from a slot; smaller
    // ones (bands) are worked on in place. Both must give the same bits.
    std::mt19937 rng(21);
    const Box frame{0, 0, 1536, 1400};  // 34 MB of float RGBA
    std::vector<Image> inputs;
    inputs.push_back(random_image(rng, frame, frame, hostile));
    for (int i = 0; i < 3; ++i) inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
    Graph g;
    NodeId acc = g.input(inputs[0], "plate");
    for (int i = 1; i < 4; ++i) acc = g.binary(BinaryOp::Over, g.input(inputs[std::size_t(i)]), acc);
    acc = g.binary(BinaryOp::Atop, g.unary(comp::UnaryOp::Darken, g.input(inputs[1]), 0.5f), acc);
    const Image whole = g.evaluate(acc);
    Image banded(frame, g.extent(acc), comp::Init::Uninitialized);
    for (int y0 = banded.data().y0; y0 < banded.data().y1; y0 += 100) {
        Image band(frame, Box{banded.data().x0, y0, banded.data().x1, std::min(y0 + 100, banded.data().y1)},
                   comp::Init::Uninitialized);
        g.evaluate_into(acc, band);
        for (int y = band.data().y0; y < band.data().y1; ++y)
            std::memcpy(banded.row(y), band.row(y), std::size_t(band.data().width()) * 16);
    }
    EXPECT_TRUE(same_bits(whole, banded));
}

}  // namespace

namespace {

TEST(GraphQueries, PendingInputIsReadOnceItsPixelsAreFilledIn) {
    // A render planned now, drawn later: the node's extent is the planned one, and the
    // pixels are whatever the image object holds when the Graph is evaluated.
    std::mt19937 rng(5);
    const Box frame{0, 0, 40, 30}, planned{3, 4, 25, 20};
    const Image base = random_image(rng, frame, frame, hostile);
    Image pending(frame, Box{});
    Graph g;
    const NodeId p = g.input_pending(pending, planned, "render");
    const NodeId root = g.binary(BinaryOp::Over, p, g.input(base, "base"));
    EXPECT_TRUE(g.is_input(p));
    EXPECT_EQ(g.extent(p), planned);
    pending = random_image(rng, frame, planned, hostile);
    Graph h;
    const NodeId want = h.binary(BinaryOp::Over, h.input(pending), h.input(base));
    EXPECT_TRUE(same_bits(g.evaluate(root), h.evaluate(want)));
}

TEST(GraphQueries, IsInputAfterSimplification) {
    const Box frame{0, 0, 8, 8};
    const Image A(frame, frame), nothing(frame, Box{});
    Graph g;
    const NodeId a = g.input(A, "A");
    EXPECT_TRUE(g.is_input(a));
    EXPECT_FALSE(g.is_input(g.clear()));
    EXPECT_FALSE(g.is_input(g.unary(comp::UnaryOp::Darken, a, 0.5f)));
    EXPECT_FALSE(g.is_input(g.input(nothing, "empty")));  // an empty input is clear
    EXPECT_TRUE(g.is_input(g.binary(BinaryOp::Over, a, g.clear())));  // A over clear is A
}

TEST(GraphQueries, InputsReadAreThoseTheSimplifiedRootsStillRead) {
    const Box frame{0, 0, 8, 8};
    const Image A(frame, frame), B(frame, frame), C(frame, frame);
    Graph g;
    const NodeId a = g.input(A, "A"), b = g.input(B, "B"), c = g.input(C, "C");
    const NodeId src = g.binary(BinaryOp::Src, a, b);  // src reads A only
    const NodeId over = g.binary(BinaryOp::Over, c, a);
    EXPECT_EQ(g.inputs_read({src}), (std::vector<const Image*>{&A}));
    EXPECT_EQ(g.inputs_read({over, src}), (std::vector<const Image*>{&C, &A}));  // each once
    EXPECT_TRUE(g.inputs_read({g.clear()}).empty());
}

TEST(GraphQueries, SubstitutedSavedValuesGiveTheSameBits) {
    // Saving an intermediate and reading the saved image in its place is exact in float32:
    // the intermediate is rounded to float either way.
    std::mt19937 rng(13);
    const Box frame{0, 0, 83, 47};
    for (int trial = 0; trial < 40; ++trial) {
        std::vector<Image> inputs;
        for (int i = 0; i < 3; ++i) inputs.push_back(random_image(rng, frame, random_box(rng, frame), hostile));
        RandomDag dag;
        build_random(rng, inputs, 2 + int(rng() % 10), dag);
        if (dag.graph.is_clear(dag.root)) continue;  // nothing to copy: the copy has no frame
        const std::vector<NodeId> order = dag.graph.schedule(dag.root);
        std::map<NodeId, const Image*> values;
        std::vector<Image> saved(order.size());
        for (std::size_t k = 0; k + 1 < order.size(); ++k)
            if (rng() % 3 == 0) {
                saved[k] = dag.graph.evaluate(order[k]);
                values.emplace(order[k], &saved[k]);
            }
        Graph copy;
        const NodeId root = dag.graph.substitute(dag.root, values, copy);
        ASSERT_TRUE(same_bits(copy.evaluate(root), dag.graph.evaluate(dag.root)))
            << "trial " << trial << "\n" << dag.graph.describe(dag.root) << "copy:\n" << copy.describe(root);
    }
}

TEST(GraphQueries, SubstituteReadsTheSavedImageInsteadOfTheNode) {
    const Box frame{0, 0, 8, 8};
    const Image A(frame, frame), B(frame, frame);
    Graph g;
    const NodeId a = g.input(A, "A");
    const NodeId d = g.unary(comp::UnaryOp::Darken, a, 0.5f);
    const NodeId root = g.binary(BinaryOp::Over, d, g.input(B, "B"));
    const Image saved = g.evaluate(d), saved_a = g.evaluate(a);
    Graph copy;
    // Inputs are never replaced: reading the saved copy of an input gains nothing.
    const NodeId r = g.substitute(root, {{d, &saved}, {a, &saved_a}}, copy);
    EXPECT_NE(copy.describe(r).find("input saved %" + std::to_string(d)), std::string::npos) << copy.describe(r);
    EXPECT_EQ(copy.inputs_read({r}), (std::vector<const Image*>{&saved, &B}));
    EXPECT_FALSE(copy.is_input(r));
}

TEST(GraphQueries, SubstituteWithNothingSavedCopiesTheDag) {
    const Box frame{0, 0, 8, 8};
    const Image A(frame, frame), B(frame, Box{2, 2, 6, 6});
    Graph g;
    const NodeId root = g.binary(BinaryOp::Atop, g.unary(comp::UnaryOp::Dissolve, g.input(A, "A"), 0.5f), g.input(B, "B"));
    Graph copy;
    const NodeId r = g.substitute(root, {}, copy);
    // The same DAG, numbered in schedule order.
    EXPECT_EQ(copy.size(), g.size());
    EXPECT_EQ(copy.extent(r), g.extent(root));
    EXPECT_NE(copy.describe(r).find("%3 = atop(%1, %2)"), std::string::npos) << copy.describe(r);
    EXPECT_TRUE(same_bits(copy.evaluate(r), g.evaluate(root)));
}

TEST(GraphQueries, DescribeProgramShowsSlotsAndTheStoreMode) {
    const Box frame{0, 0, 64, 64};
    const Image A(frame, frame), B(frame, frame), C(frame, frame);
    Graph g;
    const NodeId a = g.input(A, "A"), b = g.input(B, "B"), c = g.input(C, "C");
    // darken(A) is read after `C over B` is computed, so it lives in a slot; the chain
    // `(C over B)` -> atop works in place in the output.
    const NodeId d = g.unary(comp::UnaryOp::Darken, a, 0.5f);
    const NodeId root = g.binary(BinaryOp::Atop, d, g.binary(BinaryOp::Over, c, b));
    const std::string small = g.describe_program(root, frame);
    EXPECT_NE(small.find("program for " + comp::to_string(frame)), std::string::npos) << small;
    EXPECT_NE(small.find("store in place"), std::string::npos) << small;
    EXPECT_NE(small.find("float32"), std::string::npos) << small;
    // Slots are counted before the chain moves into the output (the span length is sized
    // on that count), so `C over B` still counts as one.
    EXPECT_NE(small.find("2 slots of 4096 pixels"), std::string::npos) << small;
    EXPECT_NE(small.find("darken(%0, 0.5)  slot 0"), std::string::npos) << small;
    EXPECT_NE(small.find("in place in the output"), std::string::npos) << small;
    EXPECT_NE(small.find("input A  read in place"), std::string::npos) << small;
    // One line a step after the totals.
    EXPECT_EQ(std::count(small.begin(), small.end(), '\n'), 1 + int(g.schedule(root).size())) << small;

    const std::string large = g.describe_program(root, Box{0, 0, 4096, 4096});  // 256 MiB of output
    EXPECT_NE(large.find("store non-temporal"), std::string::npos) << large;
    EXPECT_EQ(large.find("in place in the output"), std::string::npos) << large;

    comp::EvalOptions wide;
    wide.precision = comp::Precision::Float64;
    const std::string f64 = g.describe_program(root, frame, wide);
    EXPECT_NE(f64.find("store slot copy"), std::string::npos) << f64;
    EXPECT_NE(f64.find("float64"), std::string::npos) << f64;
    EXPECT_NE(f64.find("input A  widened into slot"), std::string::npos) << f64;

    wide.span_pixels = 100;
    EXPECT_NE(g.describe_program(root, frame, wide).find("of 100 pixels"), std::string::npos);
}

}  // namespace

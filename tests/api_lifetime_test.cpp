// The C++ API never keeps a pointer to a temporary: every call that keeps a pointer or a
// reference to its argument refuses an rvalue at compile time, checked here with
// requires-expressions (a deleted overload makes them false), so the suite compiles and
// these assertions say what is forbidden. Audited: Graph::input, input_band, input_pending
// (the Graph keeps a pointer to each input); expr::Evaluator (keeps a reference to its
// Script); Evaluator::lower (the Lowered graph points into the Evaluator). Calls that take
// pointers (expr::Inputs, StreamInput, Graph::substitute) say so in their types, and
// raster::plan's Scene comes from a shared_ptr the caller holds (render.h).
#include <gtest/gtest.h>

#include <type_traits>
#include <utility>

#include "comp/expr/script.h"
#include "comp/graph.h"
#include "comp/io.h"

namespace {

template <class T>
constexpr bool graph_takes_input = requires(comp::Graph& g, T&& image) { g.input(std::forward<T>(image)); };
template <class T>
constexpr bool graph_takes_band = requires(comp::Graph& g, T&& band) { g.input_band(std::forward<T>(band), comp::Box{}); };
template <class T>
constexpr bool graph_takes_pending =
    requires(comp::Graph& g, T&& image) { g.input_pending(std::forward<T>(image), comp::Box{}); };

static_assert(graph_takes_input<comp::Image&> && graph_takes_input<const comp::Image&>);
static_assert(!graph_takes_input<comp::Image> && !graph_takes_input<comp::Image&&>,
              "g.input(comp::read(f)) would keep a pointer to a temporary");
static_assert(graph_takes_band<comp::Image&> && !graph_takes_band<comp::Image>);
static_assert(graph_takes_pending<comp::Image&> && !graph_takes_pending<comp::Image>);

namespace expr = comp::expr;
static_assert(std::is_constructible_v<expr::Evaluator, const expr::Script&>);
static_assert(!std::is_constructible_v<expr::Evaluator, expr::Script>,
              "Evaluator(compile(text)) would keep a reference to a temporary Script");
static_assert(!std::is_constructible_v<expr::Evaluator, expr::Script&&, expr::EvaluateOptions>);

template <class E>
constexpr bool lowers = requires(E&& e, const expr::Inputs& in) { std::forward<E>(e).lower(in, 0); };
static_assert(lowers<expr::Evaluator&>);
static_assert(!lowers<expr::Evaluator&&>, "a Lowered graph points into the Evaluator");

TEST(ApiLifetime, AnImageThatOutlivesTheGraphIsAnInput) {
    comp::Image a(2, 1);
    a.set(0, 0, {0.5f, 0, 0, 0.5f});
    comp::Graph g;
    const comp::NodeId id = g.input(a);
    EXPECT_EQ(g.evaluate(id).at(0, 0), a.at(0, 0));
}

}  // namespace

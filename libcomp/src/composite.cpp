// comp — the eager API: each call is a one-node Graph, so it shares the tile loop, the
// extent rule and the exact simplifications with fused evaluation.
#include "comp/composite.h"

namespace comp {

Image composite(BinaryOp op, const Image& a, const Image& b, const EvalOptions& options) {
    Graph g;
    const NodeId na = g.input(a, "A"), nb = g.input(b, "B");
    return g.evaluate(g.binary(op, na, nb), options);
}

Image apply(UnaryOp op, const Image& a, float parameter, const EvalOptions& options) {
    Graph g;
    return g.evaluate(g.unary(op, g.input(a, "A"), parameter), options);
}

Image translate(const Image& a, int dx, int dy, const EvalOptions& options) {
    Graph g;
    return g.evaluate(g.translate(g.input(a, "A"), dx, dy), options);
}

Image crop(const Image& a, const Box& box, const EvalOptions& options) {
    Graph g;
    return g.evaluate(g.crop(g.input(a, "A"), box), options);
}

Image reframe(const Image& a, const Box& frame, const EvalOptions& options) {
    Graph g;
    return g.evaluate(g.reframe(g.input(a, "A"), frame), options);
}

Image resize(const Image& a, int width, int height, ResampleFilter filter, const EvalOptions& options) {
    Graph g;
    return g.evaluate(g.resample(g.input(a, "A"), width, height, filter), options);
}

}  // namespace comp

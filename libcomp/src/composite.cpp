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

}  // namespace comp

// Every operator as a function (comp.over(a, b), comp.dissolve(a, 0.3), ...) and as a Graph
// method, both generated from the operator table (comp::binary_ops(), comp::unary_ops()), so
// names, formulas and docstrings cannot drift from the C++ side. No Python operator (+, |, ...)
// is overloaded: numpy already gives them per-channel meanings on the arrays.
#include <pybind11/stl.h>

#include <deque>
#include <utility>
#include <string>
#include <vector>

#include "bindings.h"
#include "comp/composite.h"
#include "comp/error.h"
#include "comp/graph.h"
#include "comp/ops.h"

namespace comp::python {

namespace {

// Docstrings must outlive the module's functions: they are kept here, built once at import.
const char* keep(std::string text) {
    static std::deque<std::string> texts;
    return texts.emplace_back(std::move(text)).c_str();
}

// The Python name of an operator: the table's, with "in" (a Python keyword) as "in_".
std::string python_name(std::string_view name) { return name == "in" ? "in_" : std::string(name); }

// Every Python name of every binary operator: the table's name, the infix keyword where it
// differs and is a word ("under" for dst_over), and "held_out_by" (the paper's, as in composite.h).
std::vector<std::pair<std::string, const BinaryOpInfo*>> binary_names() {
    std::vector<std::pair<std::string, const BinaryOpInfo*>> names;
    for (const BinaryOpInfo& op : binary_ops()) {
        names.emplace_back(python_name(op.name), &op);
        if (!op.infix.empty() && op.infix != op.name && op.infix.find('-') == std::string_view::npos)
            names.emplace_back(std::string(op.infix), &op);
    }
    names.emplace_back("held_out_by", &info(BinaryOp::Out));
    return names;
}

std::string binary_doc(const BinaryOpInfo& op) {
    std::string doc = std::string(op.paper) + " (Porter & Duff): " + std::string(op.formula) +
                      "\nExtent of the result: " + std::string(to_string(extent_rule(op.op))) + ".";
    if (!op.infix.empty()) doc += "\nIn scripts: A " + std::string(op.infix) + " B, or " + std::string(op.name) + "(A, B).";
    return doc;
}

std::string unary_doc(const UnaryOpInfo& op) { return std::string(op.formula); }

EvalOptions eval_options(int threads, const std::string& precision, int span_pixels) {
    EvalOptions o;
    o.threads = checked_threads(threads);
    if (precision == "float64") o.precision = Precision::Float64;
    else if (precision != "float32")
        throw py::value_error("precision must be 'float32' or 'float64', got '" + precision + "'");
    if (span_pixels < 0) throw py::value_error("span_pixels must be >= 0 (0: chosen from the graph)");
    o.span_pixels = span_pixels;
    return o;
}

const Image& operand(const ImagePtr& im, const char* what) {
    if (!im) throw py::type_error(std::string(what) + " must be a comp.Image, not None");
    return *im;
}

// Evaluation takes its thread count through EvalOptions (its own arena, executor.cpp), so
// these release the GIL without an arena of their own: one fewer arena to enter per call.
ImagePtr binary_eager(BinaryOp op, const ImagePtr& a, const ImagePtr& b, int threads) {
    const Image &A = operand(a, "a"), &B = operand(b, "b");
    const EvalOptions o = eval_options(threads, "float32", 0);
    return without_gil(0, [&] { return std::make_shared<Image>(composite(op, A, B, o)); });
}

ImagePtr unary_eager(UnaryOp op, const ImagePtr& a, float p, int threads) {
    const Image& A = operand(a, "image");
    const EvalOptions o = eval_options(threads, "float32", 0);
    return without_gil(0, [&] { return std::make_shared<Image>(apply(op, A, p, o)); });
}

BinaryOp binary_by_name(const std::string& name) {
    if (auto op = find_binary_op(name == "in_" ? "in" : name)) return *op;
    throw py::value_error("unknown binary operator '" + name + "'");
}

UnaryOp unary_by_name(const std::string& name) {
    if (auto op = find_unary_op(name)) return *op;
    throw py::value_error("unknown unary operator '" + name + "' (darken, dissolve, opaque)");
}

void bind_eager(py::module_& m) {
    for (const auto& [name, op] : binary_names())
        m.def(name.c_str(), [o = op->op](const ImagePtr& a, const ImagePtr& b, int threads) {
            return binary_eager(o, a, b, threads);
        }, py::arg("a"), py::arg("b"), py::kw_only(), py::arg("threads") = 0, keep(binary_doc(*op)));
    for (const UnaryOpInfo& op : unary_ops()) {
        const std::string name(op.name), param(op.parameter);
        m.def(name.c_str(), [o = op.op](const ImagePtr& a, float p, int threads) { return unary_eager(o, a, p, threads); },
              py::arg("image"), py::arg(keep(param)), py::kw_only(), py::arg("threads") = 0,
              keep(unary_doc(op)));
    }
    m.def("composite", [](const std::string& op, const ImagePtr& a, const ImagePtr& b, int threads) {
        return binary_eager(binary_by_name(op), a, b, threads);
    }, py::arg("op"), py::arg("a"), py::arg("b"), py::kw_only(), py::arg("threads") = 0,
          "The binary operator named op ('over', 'dst_in', 'under', ...) applied to a and b.");
    m.def("apply", [](const std::string& op, const ImagePtr& a, float p, int threads) {
        return unary_eager(unary_by_name(op), a, p, threads);
    }, py::arg("op"), py::arg("image"), py::arg("parameter"), py::kw_only(), py::arg("threads") = 0,
          "The unary operator named op ('darken', 'dissolve', 'opaque') with its parameter.");
}

py::list operator_table() {
    py::list rows;
    for (const BinaryOpInfo& op : binary_ops())
        rows.append(py::dict(py::arg("name") = python_name(op.name), py::arg("kind") = "binary",
                             py::arg("infix") = std::string(op.infix), py::arg("paper") = std::string(op.paper),
                             py::arg("formula") = std::string(op.formula),
                             py::arg("extent") = std::string(to_string(extent_rule(op.op)))));
    for (const UnaryOpInfo& op : unary_ops())
        rows.append(py::dict(py::arg("name") = std::string(op.name), py::arg("kind") = "unary",
                             py::arg("parameter") = std::string(op.parameter),
                             py::arg("formula") = std::string(op.formula)));
    return rows;
}

}  // namespace

void bind_ops(py::module_& m) {
    bind_eager(m);
    m.def("operators", &operator_table,
          "The operator table: one dict per operator (name, kind, formula, and infix/paper/extent or parameter).");
}

// ---- Graph ------------------------------------------------------------------------------

namespace {

// A comp::Graph and the images its inputs point to, kept alive as long as the Graph.
struct PyGraph {
    Graph graph;
    std::vector<ImagePtr> inputs;

    explicit PyGraph(GraphOptions o) : graph(o) {}

    NodeId input(const ImagePtr& image, const std::string& name) {
        NodeId id = graph.input(operand(image, "image"), name);
        inputs.push_back(image);
        return id;
    }

    // A node id of this graph; comp.Error (as the C++ builder says it) otherwise.
    NodeId node(NodeId id) const {
        if (id < 0 || std::size_t(id) >= graph.size()) throw Error("graph: no node " + std::to_string(id));
        return id;
    }

    ImagePtr evaluate(NodeId root, int threads, const std::string& precision, int span_pixels, const ImagePtr& out) const {
        const EvalOptions o = eval_options(threads, precision, span_pixels);
        node(root);
        if (out) {
            without_gil(0, [&] { graph.evaluate_into(root, *out, o); });
            return out;
        }
        return without_gil(0, [&] { return std::make_shared<Image>(graph.evaluate(root, o)); });
    }
};

void bind_graph_ops(py::class_<PyGraph>& g) {
    for (const auto& [name, op] : binary_names())
        g.def(name.c_str(), [o = op->op](PyGraph& self, NodeId a, NodeId b) { return self.graph.binary(o, a, b); },
              py::arg("a"), py::arg("b"), keep(binary_doc(*op) + "\na and b are node ids; returns one."));
    for (const UnaryOpInfo& op : unary_ops()) {
        const std::string name(op.name), param(op.parameter);
        g.def(name.c_str(), [o = op.op](PyGraph& self, NodeId a, float p) { return self.graph.unary(o, a, p); },
              py::arg("node"), py::arg(keep(param)), keep(unary_doc(op)));
    }
    g.def("binary", [](PyGraph& self, const std::string& op, NodeId a, NodeId b) {
        return self.graph.binary(binary_by_name(op), a, b);
    }, py::arg("op"), py::arg("a"), py::arg("b"));
    g.def("unary", [](PyGraph& self, const std::string& op, NodeId a, float p) {
        return self.graph.unary(unary_by_name(op), a, p);
    }, py::arg("op"), py::arg("node"), py::arg("parameter"));
}

}  // namespace

void bind_graph(py::module_& m) {
    py::class_<PyGraph> g(m, "Graph",
                          "A DAG of operators over images, evaluated fused: one pass over row spans, each input pixel "
                          "read once, each output pixel written once. Nodes are ints.");
    g.def(py::init([](bool simplify, bool share) { return new PyGraph(GraphOptions{simplify, share}); }),
          py::kw_only(), py::arg("simplify") = true, py::arg("share") = true)
        .def("input", &PyGraph::input, py::arg("image"), py::arg("name") = "",
             "A node reading image (kept alive by the Graph). All inputs must share one display window.")
        .def("clear", [](PyGraph& self) { return self.graph.clear(); }, "The empty image node.")
        .def("evaluate", &PyGraph::evaluate, py::arg("node"), py::kw_only(), py::arg("threads") = 0,
             py::arg("precision") = "float32", py::arg("span_pixels") = 0, py::arg("out") = py::none(),
             "The value of node over its extent, as a new Image; with out=, over out's data window into out "
             "(zero outside the node's extent), which is returned. precision: 'float32' or 'float64' (intermediates "
             "in double, rounded once at the output). Runs without the GIL.")
        .def("extent", [](const PyGraph& self, NodeId n) { return self.graph.extent(self.node(n)); }, py::arg("node"))
        .def_property_readonly("display", [](const PyGraph& self) { return self.graph.display(); })
        .def("describe", [](const PyGraph& self, NodeId n) { return self.graph.describe(self.node(n)); }, py::arg("node"),
             "The DAG under node, one node a line, with extents.")
        .def("describe_program", [](const PyGraph& self, NodeId n, int threads) {
            return self.graph.describe_program(self.node(n), self.graph.extent(n), eval_options(threads, "float32", 0));
        }, py::arg("node"), py::kw_only(), py::arg("threads") = 0, "The compiled program evaluate() runs for node.")
        .def("__len__", [](const PyGraph& self) { return self.graph.size(); });
    bind_graph_ops(g);
}

}  // namespace comp::python

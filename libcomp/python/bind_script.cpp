// comp.compile(text).evaluate(A=img, B="b.exr", frame=12): scripts (comp::expr, script.h).
//
// A script's inputs are its free names: compile() takes every name the script uses without
// defining it as an input (the CLI's NAME=FILE), unless inputs= lists them. evaluate()
// binds each by keyword to a comp.Image or a path (read with comp.read); binding other
// names than the script's recompiles it with exactly those, so a missing one is the
// script's own E201 "undefined name" at its line and column, an extra one its W301 warning.
// `frame` is always defined (0 unless given, as in the C++ API). Warnings go to Python's warnings module.
#include <pybind11/stl.h>

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bindings.h"
#include "comp/expr/script.h"
#include "comp/io.h"

namespace comp::python {

namespace {

using expr::Diagnostic;

// Throws comp::expr::ScriptError (comp.ScriptError) if the script has errors; warns otherwise.
void raise_or_warn(const expr::Script& s) {
    if (!s.ok()) throw expr::ScriptError(s.format_diagnostics(), s.diagnostics);
    for (const Diagnostic& d : s.diagnostics)
        if (d.severity == expr::Severity::Warning) {
            const std::string text = format(d, s.source);
            if (PyErr_WarnEx(PyExc_UserWarning, text.c_str(), 2) != 0) throw py::error_already_set();
        }
}

expr::CompileOptions with_inputs(std::vector<std::string> inputs) {
    expr::CompileOptions o;
    o.inputs = std::move(inputs);
    o.frames = true;
    return o;
}

struct PyScript {
    std::string text, name, base_dir;
    std::shared_ptr<const expr::Script> script;

    PyScript(std::string t, std::string n, std::string dir, std::optional<std::vector<std::string>> inputs)
        : text(std::move(t)), name(std::move(n)), base_dir(std::move(dir)) {
        script = std::make_shared<expr::Script>(
            expr::compile(text, name, with_inputs(inputs ? *inputs : free_names()), base_dir));
        raise_or_warn(*script);
    }

    // The names the script uses without defining them (E201 when compiled with no inputs),
    // less those a statement defines: a name used in its own definition, or defined by a
    // statement with an error, is the script's error to report, not an input.
    std::vector<std::string> free_names() const {
        const expr::Script probe = expr::compile(text, name, with_inputs({}), base_dir);
        std::set<std::string> names;
        for (const Diagnostic& d : probe.diagnostics)
            if (d.code == expr::Code::UndefinedName && d.has_range) {
                const std::string n(probe.source.slice(d.range));
                if (probe.find(n) < 0) names.insert(n);
            }
        return {names.begin(), names.end()};
    }

    const std::vector<std::string>& inputs() const { return script->options.inputs; }

    // The compiled script for exactly these bound names.
    std::shared_ptr<const expr::Script> for_names(const std::vector<std::string>& names) const {
        if (std::set<std::string>(names.begin(), names.end()) == std::set<std::string>(inputs().begin(), inputs().end()))
            return script;
        auto s = std::make_shared<expr::Script>(expr::compile(text, name, with_inputs(names), base_dir));
        raise_or_warn(*s);
        return s;
    }

    ImagePtr evaluate(int frame, int threads, const std::string& precision, const py::kwargs& bindings) const;
};

ImagePtr PyScript::evaluate(int frame, int threads, const std::string& precision, const py::kwargs& bindings) const {
    std::vector<std::string> names;
    std::map<std::string, ImagePtr> images;      // bound to a comp.Image
    std::map<std::string, std::string> paths;    // bound to a file, read below without the GIL
    for (const auto& [key, value] : bindings) {
        const std::string n = key.cast<std::string>();
        names.push_back(n);
        if (py::isinstance<Image>(value)) images[n] = value.cast<ImagePtr>();
        else if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) paths[n] = path_arg(value);
        else throw py::type_error("script input " + n + " must be a comp.Image or a path, not " +
                                  std::string(py::str(value.get_type().attr("__name__"))));
    }
    const std::shared_ptr<const expr::Script> s = for_names(names);
    expr::EvaluateOptions o;
    o.eval.threads = checked_threads(threads);
    o.render_threads = o.eval.threads;
    if (precision == "float64") o.eval.precision = Precision::Float64;
    else if (precision != "float32") throw py::value_error("precision must be 'float32' or 'float64'");
    return without_gil(threads, [&] {
        std::map<std::string, Image> read_images;
        expr::Inputs inputs;
        for (const auto& [n, im] : images) inputs[n] = im.get();
        for (const auto& [n, path] : paths) inputs[n] = &(read_images[n] = read(path));
        return std::make_shared<Image>(expr::evaluate(*s, inputs, frame, o));
    });
}

void bind_diagnostic(py::module_& m) {
    py::class_<Diagnostic>(m, "Diagnostic", "One error or warning of a script, with its stable code and position.")
        .def_property_readonly("code", [](const Diagnostic& d) { return std::string(expr::info(d.code).id); })
        .def_property_readonly("severity", [](const Diagnostic& d) {
            return d.severity == expr::Severity::Error ? "error" : "warning";
        })
        .def_readonly("message", &Diagnostic::message)
        .def_readonly("note", &Diagnostic::note)
        .def_readonly("line", &Diagnostic::line)
        .def_readonly("column", &Diagnostic::column)
        .def("__repr__", [](const Diagnostic& d) {
            return "<comp.Diagnostic " + std::string(expr::info(d.code).id) + " at " + std::to_string(d.line) + ":" +
                   std::to_string(d.column) + ": " + d.message + ">";
        });
}

}  // namespace

void bind_script(py::module_& m) {
    bind_diagnostic(m);
    py::class_<PyScript>(m, "Script", "A compiled script (docs/language.md); evaluate() runs it as one fused pass.")
        .def_property_readonly("inputs", &PyScript::inputs, "The names evaluate() binds.")
        .def_property_readonly("diagnostics", [](const PyScript& s) { return s.script->diagnostics; },
                               "The warnings the script compiled with (errors raise comp.ScriptError).")
        .def_property_readonly("text", [](const PyScript& s) { return s.text; })
        .def("evaluate", &PyScript::evaluate, py::kw_only(), py::arg("frame") = 0, py::arg("threads") = 0,
             py::arg("precision") = "float32",
             "The script's result: each input bound by keyword to a comp.Image or a path (read with comp.read). "
             "Raises comp.ScriptError for a script error (a missing input, a per-frame parameter out of range), "
             "comp.Error / comp.IoError otherwise. Runs without the GIL.");
    m.def("compile", [](std::string text, std::string name, std::optional<py::object> base_dir,
                        std::optional<std::vector<std::string>> inputs) {
        return new PyScript(std::move(text), std::move(name), base_dir ? path_arg(*base_dir) : "", std::move(inputs));
    }, py::arg("text"), py::arg("name") = "<script>", py::kw_only(), py::arg("base_dir") = py::none(),
          py::arg("inputs") = py::none(),
          "Compiles a script. Its inputs are the names it uses without defining, unless inputs= lists them; "
          "load() and render() paths are relative to base_dir (None: the working directory). Raises "
          "comp.ScriptError with .line, .column and the formatted message.");
    m.def("compile_file", [](const py::object& path, std::optional<std::vector<std::string>> inputs) {
        const std::string file = path_arg(path);
        const expr::Script probe = expr::compile_file(file, with_inputs({}));  // comp.IoError if unreadable
        return new PyScript(probe.source.text(), probe.source.name(), probe.base_dir, std::move(inputs));
    }, py::arg("path"), py::kw_only(), py::arg("inputs") = py::none(),
          "Reads and compiles a script file; its load() and render() paths are relative to its folder.");
}

}  // namespace comp::python

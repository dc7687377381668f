// comp._comp: the compiled part of `import comp`, and the C++ exceptions as Python's.
//
// comp::Error -> comp.Error (a RuntimeError); comp::IoError -> comp.IoError (a comp.Error
// with .path); comp::expr::ScriptError -> comp.ScriptError (a comp.Error with .line,
// .column, .code and .diagnostics, the first error's position). std::bad_alloc stays
// MemoryError, and bad arguments are TypeError / ValueError (pybind11's and ours).
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.h"
#include "comp/error.h"
#include "comp/expr/script.h"

namespace comp::python {

namespace {

// The exception types, created once at import and kept for the module's life.
PyObject* error_type = nullptr;
PyObject* io_error_type = nullptr;
PyObject* script_error_type = nullptr;

py::object make_exception(PyObject* type, const std::string& message) {
    return py::reinterpret_borrow<py::object>(type)(message);
}

void raise_script_error(const expr::ScriptError& e) {
    py::object exc = make_exception(script_error_type, e.what());
    const expr::Diagnostic* first = nullptr;
    for (const expr::Diagnostic& d : e.diagnostics())
        if (d.severity == expr::Severity::Error) {
            first = &d;
            break;
        }
    exc.attr("line") = first ? first->line : 0;
    exc.attr("column") = first ? first->column : 0;
    exc.attr("code") = first ? std::string(expr::info(first->code).id) : std::string();
    exc.attr("diagnostics") = py::cast(e.diagnostics());
    PyErr_SetObject(script_error_type, exc.ptr());
}

void translate(std::exception_ptr p) {
    try {
        if (p) std::rethrow_exception(p);
    } catch (const expr::ScriptError& e) {
        raise_script_error(e);
    } catch (const IoError& e) {
        py::object exc = make_exception(io_error_type, e.what());
        exc.attr("path") = e.path();
        PyErr_SetObject(io_error_type, exc.ptr());
    } catch (const Error& e) {
        PyErr_SetString(error_type, e.what());
    }
}

PyObject* new_type(py::module_& m, const char* name, PyObject* base, const char* doc) {
    const std::string qualified = std::string("comp.") + name;
    PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
    if (!type) throw py::error_already_set();
    m.add_object(name, py::handle(type));
    return type;
}

}  // namespace

int checked_threads(int threads) {
    if (threads < 0 || threads > 1024) throw py::value_error("threads must be 0 (all) to 1024, got " + std::to_string(threads));
    return threads;
}

std::string path_arg(const py::handle& path) {
    // Leaked on purpose: a static py::object would be released after the interpreter is gone.
    static const py::object* fspath = new py::object(py::module_::import("os").attr("fspath"));
    py::object s = (*fspath)(path);
    if (!py::isinstance<py::str>(s)) throw py::type_error("a path must be str or os.PathLike of str, not bytes");
    return s.cast<std::string>();
}

void bind_errors(py::module_& m) {
    error_type = new_type(m, "Error", PyExc_RuntimeError,
                          "A comp operation failed; the message names what (a file, a window, an operator) and why.");
    io_error_type = new_type(m, "IoError", error_type,
                             "A file could not be read or written; .path is the file, the message starts with it.");
    script_error_type =
        new_type(m, "ScriptError", error_type,
                 "A script is wrong: .line and .column (1-based) of its first error, .code (\"E201\"), "
                 ".diagnostics (every comp.Diagnostic), and str() the formatted message with the line and a caret.");
    py::register_exception_translator(&translate);
}

}  // namespace comp::python

PYBIND11_MODULE(_comp, m) {
    namespace cp = comp::python;
    m.doc() = "comp: Porter-Duff compositing of premultiplied linear float RGBA images (docs/python.md).";
    m.attr("__version__") = COMP_VERSION;
    // While binding, the module calls itself "comp": pybind11 takes the classes' __module__
    // and the type names in every generated signature from it, so help() shows comp.Image,
    // the name users import, rather than comp._comp.Image.
    const pybind11::object own_name = m.attr("__name__");
    m.attr("__name__") = "comp";
    cp::bind_errors(m);
    cp::bind_image(m);
    cp::bind_io(m);
    cp::bind_ops(m);
    cp::bind_graph(m);
    cp::bind_script(m);
    cp::bind_render(m);
    m.attr("__name__") = own_name;
}

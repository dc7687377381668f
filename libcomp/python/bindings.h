// comp's Python module (comp._comp): what the binding files share. Each bind_*.cpp adds one
// area to the module; module.cpp calls them in order. docs/python.md is the user's view.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <utility>

#include <tbb/task_arena.h>

#include "comp/image.h"

namespace comp::python {

namespace py = pybind11;

// Python holds every Image through a shared_ptr, so that a Graph, a script evaluation or a
// numpy view can keep the images it reads alive.
using ImagePtr = std::shared_ptr<Image>;

void bind_errors(py::module_& m);
void bind_image(py::module_& m);
void bind_io(py::module_& m);
void bind_ops(py::module_& m);
void bind_graph(py::module_& m);
void bind_script(py::module_& m);
void bind_render(py::module_& m);

// The threads= argument, checked: 0 means all; negative or absurd counts are a ValueError.
int checked_threads(int threads);

// Runs f without the GIL, in a TBB arena of `threads` threads (0: all) so that the work f
// starts in parallel (file decoding, the fused evaluation, the rasterizer) uses no more.
// The arena is this call's own: two Python threads asking for different counts do not
// change each other's (a global_control would).
template <typename F>
auto without_gil(int threads, F&& f) {
    const int n = checked_threads(threads);
    py::gil_scoped_release release;
    if (n == 0) return f();
    tbb::task_arena arena(n);
    return arena.execute(std::forward<F>(f));
}

// A path argument: str or any os.PathLike (pathlib.Path), as os.fspath takes it.
std::string path_arg(const py::handle& path);

}  // namespace comp::python

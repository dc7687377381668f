// comp.Scene and comp.render: the embedded rasterizer (comp::raster, comp/raster/render.h).
// A dict in place of a scene file is turned into JSON text by the Python layer
// (comp/__init__.py) and parsed here as the file would be (docs/scene-format.md).
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "comp/raster/render.h"

namespace comp::python {

namespace {

// A loaded scene. raster::Scene is opaque outside libcomp, so Python holds it through this.
struct PyScene {
    std::shared_ptr<const raster::Scene> scene;
};

raster::Pass pass_by_name(const std::string& name) {
    if (auto p = raster::find_pass(name)) return *p;
    throw py::value_error("unknown pass '" + name + "' (color, shadow, matte, depth)");
}

ImagePtr render_scene(const PyScene& scene, const std::string& pass, std::optional<std::vector<std::string>> objects,
                      std::optional<std::vector<std::string>> lights, int samples, int threads) {
    raster::RenderRequest r;
    r.pass = pass_by_name(pass);
    r.objects = objects.value_or(std::vector<std::string>{});
    r.lights = lights.value_or(std::vector<std::string>{});
    if (samples < 0 || samples > raster::max_samples)
        throw py::value_error("samples must be 0 (the scene's) to " + std::to_string(raster::max_samples));
    r.samples = samples;
    r.threads = checked_threads(threads);
    return without_gil(threads, [&] { return std::make_shared<Image>(raster::render(*scene.scene, r)); });
}

PyScene load(const py::object& path) {
    const std::string file = path_arg(path);
    return without_gil(0, [&] { return PyScene{raster::load_scene(file)}; });
}

}  // namespace

void bind_render(py::module_& m) {
    py::class_<PyScene>(m, "Scene", "A parsed, checked scene (docs/scene-format.md).")
        .def(py::init(&load), py::arg("path"), "Loads a scene file; comp.Error names the file and field if it is wrong.")
        .def_static("from_json", [](const std::string& text, const std::string& name) {
            return PyScene{raster::parse_scene(text, name)};
        }, py::arg("text"), py::arg("name") = "<scene>",
                    "Parses scene JSON text; name prefixes messages and relative paths (meshes, textures) start "
                    "from its folder.")
        .def_property_readonly("objects", [](const PyScene& s) { return raster::object_names(*s.scene); })
        .def_property_readonly("lights", [](const PyScene& s) { return raster::light_names(*s.scene); })
        .def_property_readonly("display", [](const PyScene& s) { return raster::scene_display(*s.scene); })
        .def("render", &render_scene, py::arg("pass_") = "color", py::kw_only(), py::arg("objects") = py::none(),
             py::arg("lights") = py::none(), py::arg("samples") = 0, py::arg("threads") = 0,
             "Renders the scene: pass_ 'color', 'shadow', 'matte' or 'depth' (Z in .z); objects and lights by name "
             "(None: all); samples per pixel (0: the scene's). Only the pixels the objects can cover are in the data "
             "window. Runs without the GIL.");
}

}  // namespace comp::python

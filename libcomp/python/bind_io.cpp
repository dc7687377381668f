// comp.read / comp.write: comp::read and comp::write (comp/io.h), the alpha and colour policy
// at the I/O edge unchanged (docs/numerical-policy.md), without the GIL.
#include <pybind11/stl.h>

#include <optional>
#include <string>

#include "bindings.h"
#include "comp/io.h"

namespace comp::python {

namespace {

ImagePtr read_image(const py::object& path, std::optional<std::string> colorspace, int threads) {
    const std::string file = path_arg(path);
    ReadOptions options;
    options.colorspace = colorspace.value_or("");
    return without_gil(threads, [&] { return std::make_shared<Image>(read(file, options)); });
}

void write_image(const ImagePtr& image, const py::object& path, std::optional<std::string> data_type,
                 std::optional<std::string> compression, std::optional<std::string> colorspace, int quality,
                 int threads) {
    if (!image) throw py::type_error("comp.write: image must be a comp.Image, not None");
    const std::string file = path_arg(path);
    WriteOptions options;
    options.data_type = data_type.value_or("");
    options.compression = compression.value_or("");
    options.colorspace = colorspace.value_or("");
    options.quality = quality;
    without_gil(threads, [&] { write(*image, file, options); });
}

}  // namespace

void bind_io(py::module_& m) {
    m.def("read", &read_image, py::arg("path"), py::arg("colorspace") = py::none(), py::kw_only(),
          py::arg("threads") = 0,
          "Reads any file OpenImageIO reads into premultiplied linear RGBA (alpha 1 if absent).\n\n"
          "colorspace: the colour space the file's values are in; None: by file kind (8/16-bit PNG, JPEG, TIFF are "
          "sRGB; float and half files such as EXR are linear). Raises comp.IoError naming the file.");
    m.def("write", &write_image, py::arg("image"), py::arg("path"), py::arg("data_type") = py::none(),
          py::arg("compression") = py::none(), py::arg("colorspace") = py::none(), py::kw_only(),
          py::arg("quality") = 95, py::arg("threads") = 0,
          "Writes image to path through a temporary file renamed over it, so a failure leaves nothing half-written.\n\n"
          "data_type: 'half', 'float', 'uint8', 'uint16'; None: the format's natural type (EXR half, HDR float, "
          "others uint8). compression: an OpenImageIO name ('zip', 'piz', 'none'); None: the format's default. "
          "colorspace: None: by file kind, as for reading. quality: JPEG.");
    m.def("colorspaces", &colorspaces, "The colour spaces the active OpenColorIO config ($OCIO, or comp's built-in) offers.");
}

}  // namespace comp::python

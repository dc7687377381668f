// comp.Box and comp.Image, and the exchange with numpy.
//
// Out: an Image exports its data window through the buffer protocol as an (H, W, 4) float32
// array over its own pixels (numpy.asarray(img) copies nothing; the view keeps the Image
// alive). In: comp.Image(array) wraps the array's memory when it can be used as it is (float32,
// (H, W, 4), C-contiguous, writeable, 16-byte aligned) and copies it otherwise or when
// copy=True; a dtype other than float32 is a TypeError, a shape other than (H, W, 4) a
// ValueError. A wrapped Image holds the array's buffer (so the array stays alive and cannot be
// resized) until the Image is gone.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"

namespace comp::python {

namespace {

bool is_float32(const py::buffer_info& info) {
    return info.itemsize == 4 && (info.format == "f" || info.format == "<f" || info.format == "=f");
}

std::string shape_text(const py::buffer_info& info) {
    std::string s = "(";
    for (std::size_t i = 0; i < info.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(info.shape[i]);
    return s + (info.shape.size() == 1 ? ",)" : ")");
}

void check_pixels(const py::buffer_info& info) {
    if (!is_float32(info))
        throw py::type_error("comp.Image: expected float32 pixels, got buffer format '" + info.format +
                             "' (convert with array.astype(numpy.float32))");
    if (info.ndim != 3 || info.shape[2] != 4)
        throw py::value_error("comp.Image: expected an array of shape (height, width, 4) (premultiplied RGBA), got " +
                              shape_text(info));
    if (info.shape[0] > 0x7fffffff || info.shape[1] > 0x7fffffff)
        throw py::value_error("comp.Image: " + shape_text(info) + " is too large");
}

bool usable_as_is(const py::buffer_info& info) {
    // Rows may be padded, a window into a larger array, or bottom-up (a negative stride):
    // Image::borrow takes any row stride; pixels must be packed RGBA and 16-byte aligned.
    const auto w = info.shape[1], rows = info.strides[0];
    return !info.readonly && info.strides[2] == 4 && info.strides[1] == 16 && rows % 16 == 0 &&
           (rows >= w * 16 || -rows >= w * 16 || info.shape[0] <= 1) &&
           reinterpret_cast<std::uintptr_t>(info.ptr) % 16 == 0;
}

// Copies any strided float32 (H, W, 4) buffer into out's pixels, row by row.
void copy_strided(const py::buffer_info& info, Image& out) {
    const auto h = info.shape[0], w = info.shape[1];
    const auto* base = static_cast<const char*>(info.ptr);
    for (py::ssize_t y = 0; y < h; ++y) {
        float* dst = out.row(out.data().y0 + int(y));
        for (py::ssize_t x = 0; x < w; ++x)
            for (int c = 0; c < 4; ++c)
                std::memcpy(dst + x * 4 + c, base + y * info.strides[0] + x * info.strides[1] + c * info.strides[2], 4);
    }
}

ImagePtr from_buffer(const py::buffer& array, std::optional<Box> display, std::pair<int, int> origin, bool copy) {
    py::buffer_info info = array.request();
    check_pixels(info);
    const int h = int(info.shape[0]), w = int(info.shape[1]);
    const Box data{origin.first, origin.second, origin.first + w, origin.second + h};
    const Box frame = display.value_or(data);
    if (copy || !usable_as_is(info)) {
        auto im = std::make_shared<Image>(frame, data, Init::Uninitialized);
        copy_strided(info, *im);
        return im;
    }
    float* pixels = static_cast<float*>(info.ptr);
    // The buffer view is released (and the array let go) with the GIL held, whichever
    // thread drops the last reference to the pixels.
    auto* held = new py::buffer_info(std::move(info));
    std::shared_ptr<void> owner(held, [](void* p) {
        py::gil_scoped_acquire gil;
        delete static_cast<py::buffer_info*>(p);
    });
    const py::ssize_t row_stride = h <= 1 ? py::ssize_t(w) * 16 : held->strides[0];
    return std::make_shared<Image>(Image::borrow(frame, data, pixels, row_stride, std::move(owner)));
}

py::buffer_info pixels_view(Image& im) {
    const py::ssize_t h = im.data().height(), w = im.data().width();
    return py::buffer_info(im.pixels(), sizeof(float), py::format_descriptor<float>::format(), 3, {h, w, py::ssize_t(4)},
                           {py::ssize_t(im.row_stride()) * 4, py::ssize_t(16), py::ssize_t(4)});
}

py::object depth_view(const py::object& self) {
    Image& im = self.cast<Image&>();
    if (!im.has_depth()) return py::none();
    const py::ssize_t h = im.data().height(), w = im.data().width();
    return py::array_t<float>({h, w}, {w * 4, py::ssize_t(4)}, im.depth_row(im.data().y0), self);
}

std::string box_repr(const Box& b) {
    return "comp.Box(" + std::to_string(b.x0) + ", " + std::to_string(b.y0) + ", " + std::to_string(b.x1) + ", " +
           std::to_string(b.y1) + ")";
}

void bind_box(py::module_& m) {
    py::class_<Box>(m, "Box",
                    "A half-open integer rectangle [x0, x1) x [y0, y1); y grows downwards. Tuples (x0, y0, x1, y1) "
                    "are accepted wherever a Box is.")
        .def(py::init<>())
        .def(py::init([](int x0, int y0, int x1, int y1) { return Box{x0, y0, x1, y1}; }), py::arg("x0"),
             py::arg("y0"), py::arg("x1"), py::arg("y1"))
        .def(py::init([](const py::tuple& t) {
                 if (t.size() != 4) throw py::value_error("a Box is (x0, y0, x1, y1), got " + std::to_string(t.size()) + " values");
                 return Box{t[0].cast<int>(), t[1].cast<int>(), t[2].cast<int>(), t[3].cast<int>()};
             }),
             py::arg("box"))
        .def_readonly("x0", &Box::x0)
        .def_readonly("y0", &Box::y0)
        .def_readonly("x1", &Box::x1)
        .def_readonly("y1", &Box::y1)
        .def_property_readonly("width", &Box::width)
        .def_property_readonly("height", &Box::height)
        .def_property_readonly("empty", &Box::empty)
        .def("__iter__", [](const Box& b) { return py::iter(py::make_tuple(b.x0, b.y0, b.x1, b.y1)); })
        .def("__eq__", [](const Box& a, const Box& b) { return a == b; })
        .def("__repr__", &box_repr);
    py::implicitly_convertible<py::tuple, Box>();
}

}  // namespace

void bind_image(py::module_& m) {
    bind_box(m);
    py::class_<Image, ImagePtr>(m, "Image", py::buffer_protocol(),
                                "Premultiplied linear float32 RGBA: a data window (the pixels that exist) inside a display "
                                "window (the frame); pixels outside the data window are (0, 0, 0, 0).\n\n"
                                "numpy.asarray(img) is an (H, W, 4) float32 view of the data window, no copy.")
        .def(py::init([]() { return std::make_shared<Image>(); }))
        .def(py::init([](int width, int height) {
                 if (width < 0 || height < 0) throw py::value_error("comp.Image: width and height must be >= 0");
                 return std::make_shared<Image>(width, height);
             }),
             py::arg("width"), py::arg("height"), "A full-frame image of width x height, all (0, 0, 0, 0).")
        .def(py::init(&from_buffer), py::arg("array"), py::arg("display") = py::none(),
             py::arg("origin") = std::pair<int, int>{0, 0}, py::kw_only(), py::arg("copy") = false,
             "Pixels from an (H, W, 4) float32 array, premultiplied. The data window is W x H at origin (x, y); "
             "display defaults to it. Wraps the array's memory (no copy) when it is C-contiguous, writeable and "
             "16-byte aligned, copies it otherwise or when copy=True.")
        .def_buffer(&pixels_view)
        .def_property_readonly("display", [](const Image& im) { return im.display(); }, "The frame (a Box).")
        .def_property_readonly("data", [](const Image& im) { return im.data(); }, "The data window (a Box).")
        .def_property_readonly("shape", [](const Image& im) {
            return py::make_tuple(im.data().height(), im.data().width(), 4);
        })
        .def_property_readonly("channels", [](const Image& im) {
            std::vector<std::string> c{"R", "G", "B", "A"};
            if (im.has_depth()) c.push_back("Z");
            return c;
        }, "Channel names: R, G, B, A, and Z when the image has depth.")
        .def_property_readonly("z", &depth_view,
                               "Depth: an (H, W) float32 view of the data window (+inf where nothing was drawn), or None.")
        .def("at", [](const Image& im, int x, int y) {
            const Pixel p = im.at(x, y);
            return py::make_tuple(p[0], p[1], p[2], p[3]);
        }, py::arg("x"), py::arg("y"),
             "The pixel at (x, y) in display coordinates; (0, 0, 0, 0) outside the data window.")
        .def("copy", [](const Image& im) { return std::make_shared<Image>(im); }, "A deep copy that owns its pixels.")
        .def("__repr__", [](const Image& im) {
            return "<comp.Image display " + to_string(im.display()) + ", data " + to_string(im.data()) +
                   (im.has_depth() ? ", with Z>" : ">");
        });
}

}  // namespace comp::python

// comp — the I/O policy's building blocks, shared by io.cpp and the OpenImageIO plugin
// (libcomp/oiio/), which is loaded only when a file needs OpenImageIO: Debian's
// OpenImageIO pulls in some 250 libraries, about a second and 120 MB per process, which
// EXR-only work never pays. Internal to libcomp.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "comp/image.h"
#include "comp/io.h"

namespace comp::detail {

// Runs body(begin, end) over [0, count) in parallel spans; for per-pixel passes.
template <class Body>
void for_pixels(std::size_t count, Body body) {
    constexpr std::size_t grain = 32768;
    if (count <= grain) {
        body(std::size_t(0), count);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

enum class DataType { UInt8, UInt16, Half, Float };

inline bool is_float(DataType t) { return t == DataType::Half || t == DataType::Float; }

// Round-to-nearest of the exact value v * max (computed in double, where it is exact),
// after clamping to the format's range [0, 1]; NaN stores as 0. The one place integer
// output is quantized, so 8-bit files are correctly rounded.
template <class T>
T quantize(float v, double max) {
    if (!(v > 0.f)) return T(0);  // also NaN
    if (v >= 1.f) return T(max);
    return T(std::floor(double(v) * max + 0.5));
}

template <class T>
std::unique_ptr<T[]> quantize_all(const float* v, std::size_t n, double max) {
    std::unique_ptr<T[]> q(new T[n]);
    for_pixels(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) q[i] = quantize<T>(v[i], max);
    });
    return q;
}

std::string extension_of(const std::string& path);
std::int64_t count_nonfinite(const Image& img);
// The file's colour space: the caller's choice, else by the kind of values it stores.
std::string colorspace_for(const std::string& path, const std::string& requested, bool float_values);
// comp's working space: the config's scene_linear role.
const std::string& working_space();
// Converts premultiplied pixels whose colour is in `from` to `to` (unpremultiplying around
// a non-identity conversion).
void convert_associated(float* rgba, std::size_t count, const std::string& from, const std::string& to);
// The pixels to store, as float, in the format's channel layout, with the alpha and colour
// policy applied; `box` is the region written.
std::unique_ptr<float[]> prepare(const Image& image, const Box& box, int channels, bool associated,
                                 const std::string& colorspace);

// What libcomp_oiio.so provides: reading and writing through OpenImageIO, under the policy.
struct OiioPlugin {
    Image (*read)(const std::string& path, const ReadOptions& options, ReadReport& report);
    // Throws IoError when OpenImageIO has no writer for the file's extension.
    void (*check_writer)(const std::string& path, const std::string& ext);
    // Writes `image` to `tmp` (a temporary beside `path`) in `type` and `colorspace`.
    void (*write)(const Image& image, const std::string& path, const std::string& tmp, DataType type,
                  const std::string& colorspace, const WriteOptions& options);
};

// Loads the plugin on first use (from the folder libcomp itself was loaded from); throws
// comp::Error saying what is missing when it cannot.
const OiioPlugin& oiio();

}  // namespace comp::detail

extern "C" const comp::detail::OiioPlugin* comp_oiio_plugin();

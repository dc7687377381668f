// comp — image files. This is the edge where alpha and colour policy lives (io.cpp):
// inside comp everything is linear, premultiplied float; files are converted on the way
// in and on the way out, and nowhere else. docs/numerical-policy.md is the user-facing
// statement of that policy.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comp/image.h"

namespace comp {

struct ReadOptions {
    // The colour space the file's values are in; empty: by file kind (8/16-bit integer
    // PNG, JPEG, TIFF, ... are "sRGB"; float and half files such as EXR are "linear").
    std::string colorspace;
};

// What read() found, for callers that want to warn (the CLI does).
struct ReadReport {
    std::string colorspace;       // the colour space the file was decoded from
    bool unassociated = false;    // the file held unassociated alpha (premultiplied on read)
    bool had_alpha = false;       // false: alpha was set to 1
    std::int64_t nonfinite = 0;   // NaN/Inf values among the R,G,B,A floats read (kept as they are)
    std::vector<std::string> channels;  // the file's channel names, in file order
};

struct WriteOptions {
    std::string colorspace;   // empty: by file kind, as for reading
    // "half", "float", "uint8", "uint16"; empty: the format's natural type (EXR: half,
    // HDR: float, anything else: uint8).
    std::string data_type;
    // OpenImageIO compression name, e.g. "zip", "piz", "none"; empty: the format's default.
    std::string compression;
    int quality = 95;         // JPEG
};

// Reads any file OpenImageIO reads into premultiplied linear RGBA (alpha 1 if absent).
// Throws comp::IoError naming the file.
Image read(const std::string& path, const ReadOptions& options = {});
// The same, also saying what was found.
Image read(const std::string& path, const ReadOptions& options, ReadReport& report);

// Writes to a temporary file beside `path` and renames it over `path` on success, so a
// failure never leaves a half-written file or clobbers an existing one.
void write(const Image& image, const std::string& path, const WriteOptions& options = {});

class BandSource;  // comp/stream.h
class BandSink;

// Band-by-band EXR for comp/stream.h, under the same policy as read() and write(). The
// source decodes only the chunks a band needs (OpenEXRCore, threads across chunks); it is
// nullptr when the file is not one the fast EXR path decodes, or when options ask for a
// colour conversion (read the file whole with read() then). Depth is not served.
std::unique_ptr<BandSource> open_exr_band_source(const std::string& path, const ReadOptions& options = {});
// The sink writes each band as it comes to a temporary beside `path`, renamed over `path`
// on commit(); destroyed without commit() it removes the temporary. nullptr when `path` is
// not .exr, the data window is empty, or options ask for a colour conversion (collect the
// image and use write() then). Throws IoError for a bad data type or compression.
std::unique_ptr<BandSink> open_exr_band_sink(const std::string& path, const Box& display, const Box& data,
                                             const WriteOptions& options = {});

// The colour spaces the active OpenColorIO config ($OCIO, or comp's built-in) offers.
std::vector<std::string> colorspaces();

// The alpha policy's two primitives, exposed so that tests and tools use the very code the
// writer uses (docs/numerical-policy.md). unpremultiply: colour / alpha where alpha > 0;
// colour 0 where alpha <= 0 or alpha is NaN; a quotient that overflows (tiny or denormal
// alpha) becomes +-FLT_MAX, so finite inputs never give NaN or Inf. With
// `alpha_above_one_as_one` (what writing a format whose alpha stops at 1 uses), alpha > 1
// divides as 1, so the stored colour is the pixel over black. Alpha itself is unchanged.
void unpremultiply(float* rgba, std::size_t count, bool alpha_above_one_as_one);
// premultiply: colour * alpha, alpha unchanged.
void premultiply(float* rgba, std::size_t count);

}  // namespace comp

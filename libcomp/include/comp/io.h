// comp — image files, read and written whole. This is the edge where the alpha and colour
// policy applies (libcomp/src/io_policy.h): inside comp everything is linear, premultiplied
// float; files are converted on the way in and on the way out, and nowhere else.
// docs/numerical-policy.md is the user-facing statement of that policy. Reading and writing
// band by band, under the same policy, is comp/stream.h.
#pragma once

#include <cstddef>
#include <cstdint>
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
    // PNG: "zip:N", N the zlib level 0-9 (empty: 2, chosen for speed; 6 is zlib's default).
    std::string compression;
    int quality = 95;          // JPEG, 1-100
    std::string subsampling;   // JPEG chroma subsampling: "444", "422", "420"; empty: 420
    std::string png_filter;    // PNG row filter: "none", "sub", "up", "avg", "paeth", "all"
                               // (libspng picks per row); empty: up
};

// Reads any file OpenImageIO reads into premultiplied linear RGBA (alpha 1 if absent).
// Throws comp::IoError naming the file.
Image read(const std::string& path, const ReadOptions& options = {});
// The same, also saying what was found.
Image read(const std::string& path, const ReadOptions& options, ReadReport& report);

// Writes to a temporary file beside `path` and renames it over `path` on success, so a
// failure never leaves a half-written file or clobbers an existing one.
void write(const Image& image, const std::string& path, const WriteOptions& options = {});

// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove every temporary output
// comp has open (the files write() and the band sinks write before renaming them over
// their targets), then re-raise the signal with its default action, so the process ends as
// it would have and no ".tmp" file is left behind. A signal the process ignores (nohup's
// SIGHUP) stays ignored. For programs (the comp command calls it first thing); a library
// user with handlers of its own need not call it. The handler is async-signal-safe.
void install_signal_cleanup();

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

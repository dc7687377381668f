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
#include "comp/metadata.h"

namespace comp {

struct ReadOptions {
    // The colour space the file's values are in; empty: what the OpenColorIO config says
    // (its file rules, then float files: the scene_linear role; integer files: matte_paint,
    // color_picking, texture_paint; docs/numerical-policy.md). Built-in config: "sRGB"
    // for 8/16-bit PNG, JPEG, TIFF, ...; "linear" for float and half files such as EXR.
    std::string colorspace;
    // The AOV layer of a multi-layer EXR: "diffuse" reads diffuse.R, diffuse.G, diffuse.B
    // (and diffuse.A, else the main A). Empty: the main layer (R, G, B, A without a dot).
    std::string layer;
    // The part of a multi-part EXR, by name or index ("0", "1", ...). Empty: the only part,
    // or the one part holding the main layer's R,G,B; several such parts are an error.
    std::string part;
    // How the file stores its Z channel (comp/depth.h): "" or "distance" (comp's own),
    // "zeroisinf" (0 means nothing there), "1/z". Read into the image's depth as distance.
    std::string depth;
};

// The channels of an EXR input besides those read as its colour, alpha and depth (AOV
// layers: diffuse.R, specular.G, N.x, ...). Their pixels stay in the file: an EXR output
// whose result passes through the input (comp/pass_through.h, placed_channels) is given
// this, and its writer reads them from the file band by band as it writes, each channel in
// its own pixel type. The rule for which channels pass is docs/cli.md's.
struct OtherChannels {
    std::string path;                // the input file
    int part = 0;                    // its part
    std::vector<std::string> names;  // in the file's order
    Box data;                        // the part's data window
    // Where they land in the output: the file's pixel (x, y) is the output's (x + dx, y + dy),
    // inside `present` only; 0 elsewhere (placed_channels sets these; read() gives dx = dy = 0,
    // present = data).
    int dx = 0, dy = 0;
    Box present;
    // The file as read (size, modification time in ns): the writer refuses a file that has
    // changed since, rather than mix one file's colour with another's layers.
    std::int64_t file_size = 0, file_mtime = 0;
    // Set instead of names when channels were not kept, for a warning: which and why.
    std::string dropped;
    bool empty() const { return names.empty(); }
};

// What read() found, for callers that want to warn (the CLI does).
struct ReadReport {
    std::string colorspace;       // the colour space the file was decoded from
    bool unassociated = false;    // the file held unassociated alpha (premultiplied on read)
    bool had_alpha = false;       // false: alpha was set to 1
    std::int64_t nonfinite = 0;   // NaN/Inf values among the R,G,B,A floats read (kept as they are)
    std::vector<std::string> channels;  // the file's channel names, in file order
    int colour_channels = 3;      // 1: grey (Y) in the file, 3: R, G, B
    // The widest type of the colour and alpha channels read: "uint8", "uint16", "half" or
    // "float" (what an output's default data type follows, WriteOptions::input_data_type).
    std::string data_type;
    std::string part;             // of a multi-part file read without a choice: which part was taken
    int part_index = 0;           // the part (or subimage) read
    Metadata metadata;            // the EXR header's picture attributes (comp/metadata.h); empty for other formats
    OtherChannels other_channels; // an EXR's channels besides those read (AOVs); empty for other formats
    // A render() of a scene with "dither": true (GL_DITHER): an 8-bit output made from it is
    // dithered (WriteOptions::dither; follow_inputs() passes it on).
    bool dither = false;
};

struct WriteOptions {
    std::string colorspace;   // empty: by file kind, as for reading
    // "half", "float", "uint8", "uint16"; empty: the type follows the inputs (below), else
    // the format's natural type (EXR: half, HDR: float, anything else: uint8).
    std::string data_type;
    // The widest data type of the inputs the result comes from (ReadReport::data_type; a
    // render counts as "float"; follow_inputs() sets it). With data_type empty the output
    // takes it where the format stores it, as oiiotool does: EXR float or half (integer
    // inputs: half), TIFF any, PNG uint16 (else uint8); other formats their natural type.
    std::string input_data_type;
    // Channels: with every input grey (Y, or grey PNGs) a result whose R = G = B everywhere
    // is written grey, and with no input holding alpha a result whose alpha is 1 over the
    // whole frame is written without alpha, where the format allows both (follow_inputs()
    // sets these). force_rgba writes R, G, B, A whatever the inputs were.
    bool inputs_grey = false;
    bool inputs_alpha = true;
    bool force_rgba = false;
    // What the format cannot hold (values clamped to [0, 1] by an integer type, finite
    // values beyond half's range, a data type the format does not store) is an IoError and
    // nothing is written, instead of a WriteReport to warn with.
    bool strict = false;
    // Attributes to write into an EXR output's header (an input's ReadReport::metadata: the
    // command passes the one pass_through_input() names). Other formats do not store them.
    Metadata metadata;
    // Channels to copy into an EXR output beside R, G, B, A (and Z): the pass-through
    // input's other channels, placed (comp/pass_through.h's placed_channels). Other formats
    // do not store them: WriteReport::dropped says so.
    OtherChannels other_channels;
    // OpenImageIO compression name, e.g. "zip", "piz", "none"; empty: the format's default.
    // PNG: "zip:N", N the zlib level 0-9 (empty: 2, chosen for speed; 6 is zlib's default).
    std::string compression;
    int quality = 95;          // JPEG, 1-100
    std::string subsampling;   // JPEG chroma subsampling: "444", "422", "420"; empty: 420
    std::string png_filter;    // PNG row filter: "none", "sub", "up", "avg", "paeth", "all"
                               // (libspng picks per row); empty: up
    // GL_DITHER: an ordered 4x4 Bayer offset of -15/32 .. +15/32 of a code is added to each
    // encoded value before it is rounded to 8 bits, by its pixel's position in the frame, so
    // a smooth gradient does not band. PNG and JPEG outputs with 8-bit samples only (16-bit
    // and float outputs are not dithered; other 8-bit formats say so in WriteReport). Off by
    // default; follow_inputs() turns it on for a result made from a dithered render.
    bool dither = false;
};

// What write() had to give up, for callers that warn (the CLI does, once per output).
struct WriteReport {
    std::string data_type;          // the type written
    int channels = 4;               // 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
    std::int64_t clamped = 0;       // values outside [0, 1] (or NaN) stored by an integer type as 0 or 1
    std::int64_t half_overflow = 0; // finite values beyond half's range, stored as +-inf
    std::string type_note;          // a data type the format cannot store, and what was written instead
    std::vector<std::string> other_channels;  // WriteOptions::other_channels written (EXR)
    bool depth = false;             // Z written (float)
    // Channels given that the output did not store (other channels or Z in a PNG, ...),
    // and why: "" when none. Not a loss of values, so --strict does not refuse it.
    std::string dropped;
    // "" when nothing was lost; else one line saying what, for a warning.
    std::string losses() const;
};

// Sets options' input_data_type, inputs_grey and inputs_alpha from the reports of the
// inputs the result comes from (bound files, load()s, renders).
void follow_inputs(WriteOptions& options, const std::vector<ReadReport>& inputs);

// Reads any file OpenImageIO reads into premultiplied linear RGBA (alpha 1 if absent).
// Throws comp::IoError naming the file.
Image read(const std::string& path, const ReadOptions& options = {});
// The same, also saying what was found.
Image read(const std::string& path, const ReadOptions& options, ReadReport& report);

// Writes to a temporary file beside `path` and renames it over `path` on success, so a
// failure never leaves a half-written file or clobbers an existing one.
void write(const Image& image, const std::string& path, const WriteOptions& options = {});
// The same, also saying what was lost (or, with options.strict, throwing IoError instead).
void write(const Image& image, const std::string& path, const WriteOptions& options, WriteReport& report);

// Checks, before anything is computed, what write() checks first about `path` and
// `options`: the format, data type, compression and colour space (OptionError), and that
// the folder exists (IoError). Writes nothing.
void check_output(const std::string& path, const WriteOptions& options = {});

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

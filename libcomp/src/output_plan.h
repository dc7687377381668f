// comp — the output plan (internal to libcomp): everything decided about an output file
// before a byte of it is written.
//
// write() and the EXR band sink both start here, so an output is checked once, by one set
// of rules with one set of messages: the format (by extension), the data type, the
// compression, the colour space, the channels the format stores, whether its alpha is
// associated, and that the folder exists. Writers then only carry the plan out.
#pragma once

#include <string>

#include "comp/io.h"
#include "exr_io.h"
#include "io_policy.h"

namespace comp::detail {

struct OutputPlan {
    std::string path;  // the target, as given; errors name it
    std::string ext;   // lower case, without the dot
    // Written by comp's EXR writer (exr_io.h); otherwise by OpenImageIO's writer for ext.
    bool exr = false;
    DataType type = DataType::Half;
    std::string colorspace;  // the config's name for the space the stored values are in
    // 4: RGBA; 3: RGB, for formats without alpha, which store the colour over black, and
    // for results with no alpha to add (fit_channels).
    int channels = 4;
    // Stored as grey (Y, or Y + A): channels 3 and 4 become 1 and 2 (fit_channels).
    bool grey = false;
    // The file holds premultiplied colour: EXR and other float files do; integer files hold
    // unassociated alpha (their alpha stops at 1).
    bool associated = true;
    std::string compression;  // checked here for EXR; passed on to OpenImageIO otherwise
    int quality = 95;         // JPEG
    std::string type_note;    // a data type asked for that the format cannot store (WriteReport)
    bool strict = false;      // WriteOptions::strict
    Metadata metadata;        // WriteOptions::metadata, written by the EXR writer
    OtherChannels other_channels;  // WriteOptions::other_channels, copied by the EXR writer
    std::string subsampling;  // JPEG: "444", "422", "420"; empty: 420
    std::string png_filter;   // PNG: "none", "sub", "up", "avg", "paeth", "all"; empty: up
    bool dither = false;      // WriteOptions::dither, for an 8-bit PNG or JPEG (codec8.cpp)

    // The stored values are in another colour space than the working space.
    bool converts_colour() const;
    exr::PixelType exr_pixel_type() const { return type == DataType::Float ? exr::PixelType::Float : exr::PixelType::Half; }
};

// True when `path` names an EXR output (.exr, .sxr, .mxr, any case).
bool is_exr_output(const std::string& path);

// Resolves and checks an output; throws IoError naming `path` for the first problem found:
// OptionError for what the options ask that no file could do (no extension, an unknown or
// unstorable data type, an unknown compression, an extension no writer takes, an unknown
// colour space), IoError for the rest (a missing folder, a config without a default). Loads
// the OpenImageIO module for formats other than EXR.
OutputPlan plan_output(const std::string& path, const WriteOptions& options);

// Drops what the image adds nothing to, as WriteOptions says (inputs_alpha, inputs_grey,
// force_rgba): alpha that is 1 over the whole frame when no input had alpha; colour that
// is grey everywhere when every input was grey. For whole images (write()); band sinks keep
// the planned channels, since their header is written before the pixels are seen.
void fit_channels(OutputPlan& plan, const Image& image, const WriteOptions& options);
// Alpha exactly 1 at every pixel of `box`, which lies in image's data window: the test by
// which an output of inputs without alpha is written RGB (fit_channels; a streamed PNG's
// bands, codec8.cpp).
bool alpha_is_one(const Image& image, const Box& box);

const char* data_type_name(DataType t);

// What output `path`, given `depth` and `other` channels, leaves out, and why, for
// WriteReport::dropped ("" when nothing): formats other than EXR store neither; `other`'s
// own `dropped` (channels placed_channels could not keep) is said too.
std::string dropped_channels(const std::string& path, bool depth, const OtherChannels& other);

// With plan.strict, throws IoError naming the output when `report` says values were lost
// (before the file is committed, so nothing is published).
void refuse_losses(const OutputPlan& plan, const WriteReport& report);

}  // namespace comp::detail

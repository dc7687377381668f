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
    // 4: RGBA; 3: RGB, for formats without alpha, which store the colour over black.
    int channels = 4;
    // The file holds premultiplied colour: EXR and other float files do; integer files hold
    // unassociated alpha (their alpha stops at 1).
    bool associated = true;
    std::string compression;  // checked here for EXR; passed on to OpenImageIO otherwise
    int quality = 95;         // JPEG
    std::string subsampling;  // JPEG: "444", "422", "420"; empty: 420
    std::string png_filter;   // PNG: "none", "sub", "up", "avg", "paeth", "all"; empty: up

    // The stored values are in another colour space than the working space.
    bool converts_colour() const;
    exr::PixelType exr_pixel_type() const { return type == DataType::Float ? exr::PixelType::Float : exr::PixelType::Half; }
};

// True when `path` names an EXR output (.exr, .sxr, .mxr, any case).
bool is_exr_output(const std::string& path);

// Resolves and checks an output; throws IoError naming `path` for the first problem found
// (no extension, a missing folder, an unknown or unstorable data type, an unknown
// compression, an extension no writer takes, an unknown colour space). Loads the
// OpenImageIO module for formats other than EXR.
OutputPlan plan_output(const std::string& path, const WriteOptions& options);

}  // namespace comp::detail

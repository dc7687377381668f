// comp — the output plan: one set of output checks for write() and the EXR band sink
// (output_plan.h).
#include "output_plan.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "codec8.h"
#include "color.h"
#include "comp/error.h"
#include "oiio_module.h"

namespace comp::detail {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::string extension_of(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    return lower(ext.empty() ? ext : ext.substr(1));
}

bool is_exr_extension(const std::string& ext) { return ext == "exr" || ext == "sxr" || ext == "mxr"; }

// The type an output takes without --data-type: the inputs' widest type where the format
// stores it (oiiotool's rule), else the format's natural type (EXR half, HDR float, uint8).
DataType default_data_type(const std::string& ext, const std::string& inputs) {
    if (is_exr_extension(ext)) return inputs == "float" ? DataType::Float : DataType::Half;
    if (ext == "hdr") return DataType::Float;
    if (ext == "tif" || ext == "tiff")
        return inputs == "float"    ? DataType::Float
               : inputs == "half"   ? DataType::Half
               : inputs == "uint16" ? DataType::UInt16
                                    : DataType::UInt8;
    if (ext == "png" && inputs == "uint16") return DataType::UInt16;
    return DataType::UInt8;
}

DataType parse_data_type(const std::string& path, const std::string& name, const std::string& ext,
                         const std::string& inputs) {
    if (name.empty()) return default_data_type(ext, inputs);
    if (name == "uint8") return DataType::UInt8;
    if (name == "uint16") return DataType::UInt16;
    if (name == "half") return DataType::Half;
    if (name == "float") return DataType::Float;
    throw OptionError(path, "unknown data type '" + name + "' (known: uint8, uint16, half, float)");
}

}  // namespace

bool OutputPlan::converts_colour() const { return !color::is_identity(working_space(), colorspace); }

bool is_exr_output(const std::string& path) { return is_exr_extension(extension_of(path)); }

OutputPlan plan_output(const std::string& path, const WriteOptions& options) {
    OutputPlan plan;
    plan.path = path;
    plan.ext = extension_of(path);
    if (plan.ext.empty()) throw OptionError(path, "no file extension to choose an image format by");
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw IoError(path, "folder '" + parent.string() + "' does not exist");
    plan.type = parse_data_type(path, options.data_type, plan.ext, options.input_data_type);
    plan.exr = is_exr_extension(plan.ext);
    if (plan.exr) {
        if (!is_float(plan.type)) throw OptionError(path, "EXR stores half or float, not '" + options.data_type + "'");
        try {
            exr::check_compression(options.compression);
        } catch (const Error& e) {
            throw OptionError(path, e.what());
        }
    } else {
        // PNG and JPEG are comp's own (codec8.h): no OpenImageIO module to load for them.
        plan.channels = codec_writes(plan.ext) ? codec_channels(plan.ext) : oiio().writer_channels(path, plan.ext);
        if ((plan.ext == "png" || plan.ext == "jpg" || plan.ext == "jpeg") && is_float(plan.type))
            throw OptionError(path, "." + plan.ext + " files store integers; use data type uint8 or uint16");
        plan.associated = is_float(plan.type);
        if ((plan.ext == "jpg" || plan.ext == "jpeg") && plan.type == DataType::UInt16) {
            // libjpeg stores 8 bits a channel: OpenImageIO writes uint8 whatever it is asked.
            plan.type = DataType::UInt8;
            plan.type_note = "JPEG stores 8 bits per channel: wrote uint8, not the uint16 asked for";
        }
    }
    plan.colorspace = colorspace_for(path, options.colorspace, is_float(plan.type));
    plan.compression = options.compression;
    plan.quality = options.quality;
    plan.strict = options.strict;
    plan.metadata = options.metadata;
    if (plan.exr) plan.other_channels = options.other_channels;
    if (plan.strict && !plan.type_note.empty()) throw IoError(path, plan.type_note + " (--strict)");
    // Dithering is the 8-bit encoder's (codec8.cpp); OpenImageIO's writers do not get it.
    plan.dither = options.dither && plan.type == DataType::UInt8 && codec_writes(plan.ext);
    if (options.dither && plan.type == DataType::UInt8 && !codec_writes(plan.ext) && plan.type_note.empty())
        plan.type_note = "not dithered: dithering applies to 8-bit PNG and JPEG outputs only";
    plan.subsampling = options.subsampling;
    plan.png_filter = options.png_filter;
    return plan;
}

const char* data_type_name(DataType t) {
    switch (t) {
        case DataType::UInt8: return "uint8";
        case DataType::UInt16: return "uint16";
        case DataType::Half: return "half";
        case DataType::Float: return "float";
    }
    return "";
}

bool alpha_is_one(const Image& image, const Box& box) {
    for (int y = box.y0; y < box.y1; ++y) {
        const float* p = image.pixel(box.x0, y);
        for (int x = 0; x < box.width(); ++x)
            if (p[std::size_t(x) * 4 + 3] != 1.f) return false;
    }
    return true;
}

namespace {

// True when alpha is exactly 1 over the whole display window (so dropping it loses nothing).
bool opaque_over_frame(const Image& image) {
    if (!image.data().contains(image.display()) || image.display().empty()) return false;
    return alpha_is_one(image, image.display());
}

// True when R = G = B at every pixel of the data window (the stored region outside it is 0).
bool grey_everywhere(const Image& image) {
    bool grey = true;
    image.for_each_row([&](const float* p, std::size_t n) {
        for (std::size_t i = 0; grey && i < n; ++i, p += 4) grey = p[0] == p[1] && p[1] == p[2];
    });
    return grey;
}

}  // namespace

void fit_channels(OutputPlan& plan, const Image& image, const WriteOptions& options) {
    if (options.force_rgba) return;
    if (plan.channels == 4 && !options.inputs_alpha && opaque_over_frame(image)) plan.channels = 3;
    // Grey (and grey + alpha) only where the writer is known to store it as such.
    const bool grey_format = plan.ext == "png" || plan.ext == "tif" || plan.ext == "tiff" ||
                             ((plan.ext == "jpg" || plan.ext == "jpeg") && plan.channels == 3);
    plan.grey = grey_format && options.inputs_grey && grey_everywhere(image);
}


std::string dropped_channels(const std::string& path, bool depth, const OtherChannels& other) {
    std::string out = other.dropped.empty() ? "" : other.dropped + " not written";
    const std::string ext = extension_of(path);
    if (is_exr_extension(ext) || (!depth && other.empty())) return out;
    std::string what = depth ? "Z" : "";
    if (!other.empty()) {
        std::string names;
        for (std::size_t i = 0; i < other.names.size() && i < 4; ++i) names += (i ? ", " : "") + other.names[i];
        if (other.names.size() > 4) names += ", ...";
        what += (depth ? " and " : "") + std::to_string(other.names.size()) + " other channel(s) of " + other.path +
                " (" + names + ")";
    }
    return out + (out.empty() ? "" : "; ") + what + " not written: ." + ext + " stores colour and alpha only";
}

}  // namespace comp::detail

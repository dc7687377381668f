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

DataType parse_data_type(const std::string& path, const std::string& name, const std::string& ext) {
    if (name.empty()) return is_exr_extension(ext) ? DataType::Half : ext == "hdr" ? DataType::Float : DataType::UInt8;
    if (name == "uint8") return DataType::UInt8;
    if (name == "uint16") return DataType::UInt16;
    if (name == "half") return DataType::Half;
    if (name == "float") return DataType::Float;
    throw IoError(path, "unknown data type '" + name + "' (known: uint8, uint16, half, float)");
}

}  // namespace

bool OutputPlan::converts_colour() const { return !color::is_identity(working_space(), colorspace); }

bool is_exr_output(const std::string& path) { return is_exr_extension(extension_of(path)); }

OutputPlan plan_output(const std::string& path, const WriteOptions& options) {
    OutputPlan plan;
    plan.path = path;
    plan.ext = extension_of(path);
    if (plan.ext.empty()) throw IoError(path, "no file extension to choose an image format by");
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw IoError(path, "folder '" + parent.string() + "' does not exist");
    plan.type = parse_data_type(path, options.data_type, plan.ext);
    plan.exr = is_exr_extension(plan.ext);
    if (plan.exr) {
        if (!is_float(plan.type)) throw IoError(path, "EXR stores half or float, not '" + options.data_type + "'");
        try {
            exr::check_compression(options.compression);
        } catch (const Error& e) {
            throw IoError(path, e.what());
        }
    } else {
        // PNG and JPEG are comp's own (codec8.h): no OpenImageIO module to load for them.
        plan.channels = codec_writes(plan.ext) ? codec_channels(plan.ext) : oiio().writer_channels(path, plan.ext);
        if ((plan.ext == "png" || plan.ext == "jpg" || plan.ext == "jpeg") && is_float(plan.type))
            throw IoError(path, "." + plan.ext + " files store integers; use data type uint8 or uint16");
        plan.associated = is_float(plan.type);
    }
    plan.colorspace = colorspace_for(path, options.colorspace, is_float(plan.type));
    plan.compression = options.compression;
    plan.quality = options.quality;
    plan.subsampling = options.subsampling;
    plan.png_filter = options.png_filter;
    return plan;
}

}  // namespace comp::detail

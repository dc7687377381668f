// comp — reading and writing whole images (comp/io.h): which path handles a file, and the
// order of the steps. The pieces live beside it, one idea each:
//   io_policy.h     the alpha and colour policy at the I/O edge
//   output_plan.h   the checks and decisions about an output, shared with the band sink
//   atomic_file.h   temporary beside the target, renamed on success, removed on failure
//   exr_io.h        comp's fast EXR decoder and writer
//   codec8.h        PNG (libspng) and JPEG (TurboJPEG), comp's own
//   oiio_module.h   the OpenImageIO module, for every other format
//   exr_band.cpp    the same EXR path band by band (comp/stream.h)
#include "comp/io.h"

#include <filesystem>
#include <optional>

#include "atomic_file.h"
#include "codec8.h"
#include "color.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "exr_io.h"
#include "io_policy.h"
#include "oiio_module.h"
#include "output_plan.h"

namespace comp {
namespace {

namespace fs = std::filesystem;
using namespace detail;

Image read_file(const std::string& path, const ReadOptions& options, ReadReport& report) {
    report = ReadReport{};
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(path, "no such file");
    if (fs::is_directory(path, ec)) throw IoError(path, "is a folder, not an image file");
    // Before anything opens it: a FIFO would block the first open (is_exr's), a device
    // would be read without end.
    require_regular_file(path, "image");
    if (exr::is_exr(path)) {
        if (std::optional<Image> img = exr::read(path, report)) {
            // An EXR holds associated values: as they are, unless told they are not linear.
            report.colorspace = colorspace_for(path, options.colorspace, true);
            convert_associated(img->pixels(), img->pixel_count(), report.colorspace, working_space());
            return std::move(*img);
        }
    }
    if (std::optional<Image> img = read_codec(path, options, report)) return std::move(*img);
    return oiio().read(path, options, report);
}

// An EXR holds associated values, so only a colour space other than the working space
// costs a converted copy.
void write_exr(const Image& image, const OutputPlan& plan, AtomicFile& file) {
    if (!plan.converts_colour()) {
        exr::write(image, file, plan.exr_pixel_type(), plan.compression);
        return;
    }
    Image converted = image;
    convert_associated(converted.pixels(), converted.pixel_count(), working_space(), plan.colorspace);
    exr::write(converted, file, plan.exr_pixel_type(), plan.compression);
}

}  // namespace

Image read(const std::string& path, const ReadOptions& options) {
    ReadReport report;
    return read(path, options, report);
}

Image read(const std::string& path, const ReadOptions& options, ReadReport& report) {
    try {
        return read_file(path, options, report);
    } catch (const LimitError& e) {
        // The size the file's header asked for, named by the file rather than by a temporary.
        throw IoError(path, e.what());
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory for an image of this size");
    }
}

void write(const Image& image, const std::string& path, const WriteOptions& options) {
    const OutputPlan plan = plan_output(path, options);
    // Nothing lost: everything goes to a temporary that replaces the target only on success.
    AtomicFile file(path);
    try {
        if (plan.exr) write_exr(image, plan, file);
        else if (codec_writes(plan.ext)) write_codec(image, plan, file);
        else oiio().write(image, plan, file);
        file.commit();
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(path, e.what());
    }
}

std::vector<std::string> colorspaces() { return color::names(); }

}  // namespace comp

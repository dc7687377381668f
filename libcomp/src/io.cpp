// comp — reading and writing whole images (comp/io.h): which path handles a file, and the
// order of the steps. The pieces live beside it, one idea each:
//   io_policy.h     the alpha and colour policy at the I/O edge
//   output_plan.h   the checks and decisions about an output, shared with the band sink
//   atomic_file.h   temporary beside the target, renamed on success, removed on failure
//   exr_io.h        comp's fast EXR decoder and writer
//   codec8.h        PNG (libspng) and JPEG (libjpeg-turbo), comp's own
//   oiio_module.h   the OpenImageIO module, for every other format
//   exr_band.cpp    the same EXR path band by band (comp/stream.h)
#include "comp/io.h"

#include <filesystem>
#include <optional>

#include "atomic_file.h"
#include "codec8.h"
#include "color.h"
#include "comp/depth.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "exr_io.h"
#include "exr_other_channels.h"
#include "io_policy.h"
#include "metadata.h"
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
        if (std::optional<Image> img = exr::read(path, options, report)) {
            // An EXR holds associated values: as they are, unless told they are not linear.
            report.colorspace = colorspace_for(path, options.colorspace, true);
            convert_associated(img->pixels(), img->pixel_count(), report.colorspace, working_space());
            return std::move(*img);
        }
    }
    if (std::optional<Image> img = read_codec(path, options, report)) return std::move(*img);
    Image img = oiio().read(path, options, report);
    // The general path reads EXRs the fast path declines (uint channels, ...): their
    // header's picture attributes are read here, where OpenEXR is at hand.
    if (exr::is_exr(path)) {
        report.metadata = read_exr_metadata(path, report.part_index);
        report.other_channels = exr::find_other_channels(path, report.part_index, options.layer);
    }
    return img;
}

// An EXR holds associated values, so only a colour space other than the working space
// costs a converted copy.
void write_exr(const Image& image, const OutputPlan& plan, AtomicFile& file, WriteReport& report) {
    if (plan.type == DataType::Half)
        image.for_each_row([&](const float* row, std::size_t n) { report.half_overflow += count_half_overflow(row, n * 4); });
    if (!plan.converts_colour()) {
        exr::write(image, file, plan.exr_pixel_type(), plan.compression, {false, &plan.metadata, &plan.other_channels});
        return;
    }
    Image converted = image;
    convert_associated(converted.pixels(), converted.pixel_count(), working_space(), plan.colorspace);
    exr::write(converted, file, plan.exr_pixel_type(), plan.compression, {false, &plan.metadata, &plan.other_channels});
}

// Every path reads Z as the file stores it; inside comp it is a distance (comp/depth.h).
Image with_distance_depth(Image img, const std::string& path, const std::string& convention) {
    const std::optional<DepthConvention> from = parse_depth_convention(convention);
    if (!from)
        throw IoError(path, "unknown depth convention '" + convention + "' (known: " + depth_convention_names() + ")");
    depth_to_distance(img, *from);
    return img;
}

}  // namespace

Image read(const std::string& path, const ReadOptions& options) {
    ReadReport report;
    return read(path, options, report);
}

Image read(const std::string& path, const ReadOptions& options, ReadReport& report) {
    try {
        return with_distance_depth(read_file(path, options, report), path, options.depth);
    } catch (const LimitError& e) {
        // The size the file's header asked for, named by the file rather than by a temporary.
        throw IoError(path, e.what());
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory for an image of this size");
    }
}

void write(const Image& image, const std::string& path, const WriteOptions& options) {
    WriteReport report;
    write(image, path, options, report);
}

void write(const Image& image, const std::string& path, const WriteOptions& options, WriteReport& report) {
    report = WriteReport{};
    OutputPlan plan = plan_output(path, options);
    // comp's EXR writer stores R, G, B, A (docs/numerical-policy.md); other formats drop
    // what the result adds nothing to.
    if (!plan.exr) fit_channels(plan, image, options);
    report.data_type = data_type_name(plan.type);
    report.type_note = plan.type_note;
    report.channels = plan.grey ? plan.channels - 2 : plan.channels;
    report.depth = plan.exr && image.has_depth();
    if (plan.exr) report.other_channels = plan.other_channels.names;
    report.dropped = dropped_channels(path, image.has_depth(), options.other_channels);
    // Nothing lost: everything goes to a temporary that replaces the target only on success.
    AtomicFile file(path);
    try {
        if (plan.exr) write_exr(image, plan, file, report);
        else if (codec_writes(plan.ext) && !plan.grey) write_codec(image, plan, file, report);
        else oiio().write(image, plan, file, report);
        refuse_losses(plan, report);  // --strict: the temporary is removed, nothing published
        file.commit();
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(path, e.what());
    }
}

void check_output(const std::string& path, const WriteOptions& options) { plan_output(path, options); }

std::vector<std::string> colorspaces() { return color::names(); }

}  // namespace comp

// comp — band-by-band EXR for streaming (comp/stream.h): the source and sink that put the
// fast EXR path (exr_io.h) behind BandSource and BandSink. They serve only files in the
// working space, where the policy is the identity, so no pixel is converted here; anything
// else declines (nullptr) and the caller reads or writes the image whole.
#include <memory>
#include <string>

#include "atomic_file.h"
#include "color.h"
#include "comp/depth.h"
#include "comp/error.h"
#include "comp/stream.h"
#include "exr_io.h"
#include "io_policy.h"
#include "output_plan.h"

namespace comp {
namespace {

using detail::AtomicFile;

class ExrBandSource : public BandSource {
  public:
    ExrBandSource(std::unique_ptr<exr::Reader> reader, ReadReport report, DepthConvention convention)
        : reader_(std::move(reader)), report_(std::move(report)), convention_(convention) {}
    Box display() const override { return reader_->display(); }
    Box data() const override { return reader_->data(); }
    bool has_depth() const override { return reader_->has_depth(); }
    void read(Image& band) override {
        reader_->read_rows(band);
        depth_to_distance(band, convention_);
    }
    ReadReport report() const override {
        ReadReport r = report_;
        r.nonfinite = reader_->nonfinite();
        return r;
    }

  private:
    std::unique_ptr<exr::Reader> reader_;
    ReadReport report_;
    DepthConvention convention_;
};

// Writes each band into an AtomicFile, published on commit(). The header is written with
// the first band, which says whether the output has Z (a band with depth: comp::stream
// gives every band of a result that carries depth one).
class ExrBandSink : public BandSink {
  public:
    ExrBandSink(const detail::OutputPlan& plan, const Box& display, const Box& data)
        : plan_(plan), display_(display), data_(data), file_(plan.path) {
        report_.data_type = detail::data_type_name(plan.type);
        report_.other_channels = plan.other_channels.names;
        report_.dropped = detail::dropped_channels(plan.path, false, plan.other_channels);
    }
    void write(const Image& band) override {
        if (!writer_) {
            report_.depth = band.has_depth();
            writer_ = std::make_unique<exr::Writer>(
                file_, display_, data_, plan_.exr_pixel_type(), plan_.compression,
                exr::WriterExtras{band.has_depth(), &plan_.metadata, &plan_.other_channels});
        }
        if (plan_.type == detail::DataType::Half)
            report_.half_overflow += detail::count_half_overflow(band.pixels(), band.pixel_count() * 4);
        writer_->write_rows(band);
    }
    void commit() override {
        if (!writer_) throw IoError(plan_.path, "EXR writer: no rows were written");
        writer_->finish();
        detail::refuse_losses(plan_, report_);  // --strict: the temporary is removed
        file_.commit();
    }
    WriteReport report() const override { return report_; }
    // Its state is its own (the file, the writer, the report): any one thread may feed it.
    bool writes_in_background() const override { return true; }

  private:
    detail::OutputPlan plan_;
    Box display_, data_;
    WriteReport report_;
    AtomicFile file_;  // declared first: the writer is destroyed (and stops writing) first
    std::unique_ptr<exr::Writer> writer_;
};

}  // namespace

std::unique_ptr<BandSource> open_exr_band_source(const std::string& path, const ReadOptions& options) {
    if (!exr::is_exr(path)) return nullptr;
    // An EXR holds associated values in the working space unless told otherwise.
    const std::string colorspace = detail::colorspace_for(path, options.colorspace, true);
    if (!color::is_identity(colorspace, detail::working_space())) return nullptr;
    ReadReport report;
    std::unique_ptr<exr::Reader> reader = exr::Reader::open(path, options, &report);
    if (!reader) return nullptr;
    report.colorspace = colorspace;
    const std::optional<DepthConvention> convention = parse_depth_convention(options.depth);
    if (!convention)
        throw IoError(path, "unknown depth convention '" + options.depth + "' (known: " + depth_convention_names() + ")");
    return std::make_unique<ExrBandSource>(std::move(reader), std::move(report), *convention);
}

std::unique_ptr<BandSink> open_exr_band_sink(const std::string& path, const Box& display, const Box& data,
                                             const WriteOptions& options) {
    if (!detail::is_exr_output(path) || data.empty()) return nullptr;
    const detail::OutputPlan plan = detail::plan_output(path, options);
    if (plan.converts_colour()) return nullptr;
    return std::make_unique<ExrBandSink>(plan, display, data);
}

}  // namespace comp

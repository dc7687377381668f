// comp — PNG and JPEG without OpenImageIO: which files and outputs take the path, and the
// rows of the frame a PNG or JPEG stores (codec8.h).
#include "codec8.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <vector>

#include "comp/error.h"
#include "comp/limits.h"

namespace comp::detail {
namespace {

// Turns bands over the data window into the rows of `frame` a PNG or JPEG stores: rows and
// columns of the frame outside the data window are (0,0,0,0), data outside the frame is not
// stored, as the OpenImageIO path does. Each row is encoded by the policy (SampleEncoder).
class FrameRows {
  public:
    FrameRows(const OutputPlan& plan, const Box& frame, std::unique_ptr<RowWriter> writer)
        : frame_(frame),
          encoder_(plan.colorspace, plan.type, plan.channels),
          dither_(plan.dither),
          writer_(std::move(writer)),
          row_(std::size_t(frame.width()) * 4),
          samples_(std::size_t(frame.width()) * plan.channels * (plan.type == DataType::UInt16 ? 2 : 1)),
          next_(frame.y0) {}

    // With `exact`, the pixels whose float values lie within its error bound of a rounding
    // threshold are encoded again from their exact composite, so that every byte is the
    // correctly rounded one (docs/numerical-policy.md, "Correctly rounded 8-bit output").
    void write(const Image& band, ExactPixels* exact = nullptr) {
        const Box& b = band.data();
        // A dithered output is not meant to be correctly rounded: its noise is the point.
        if (!encoder_.rounds_exactly() || dither_) exact = nullptr;
        for (int y = std::max(b.y0, frame_.y0); y < std::min(b.y1, frame_.y1); ++y) {
            empty_rows_until(y);
            std::fill(row_.begin(), row_.end(), 0.f);
            const Box inside = intersect(Box{frame_.x0, y, frame_.x1, y + 1}, b);
            if (!inside.empty())
                std::memcpy(row_.data() + std::size_t(inside.x0 - frame_.x0) * 4, band.pixel(inside.x0, y),
                            std::size_t(inside.width()) * 16);
            if (exact && !inside.empty()) {
                encoder_.encode(row_.data(), row_.size() / 4, samples_.data());
                refine(*exact, y);
                writer_->write_row(samples_.data());
                ++next_;
            } else {
                emit();
            }
        }
    }

    void finish() {
        empty_rows_until(frame_.y1);
        writer_->finish();
    }
    std::int64_t clamped() const { return encoder_.clamped(); }

  private:
    void refine(ExactPixels& exact, int y) {
        near_.clear();
        encoder_.near_ties(row_.data(), row_.size() / 4, samples_.data(), exact.error(), near_);
        const std::size_t channels = samples_.size() / (row_.size() / 4);
        // Pixels apart: each writes its own samples.
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, near_.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t j = r.begin(); j != r.end(); ++j) {
                double value[4];
                exact.value(frame_.x0 + int(near_[j]), y, value);
                encoder_.encode_exact(value, samples_.data() + near_[j] * channels);
            }
        });
    }
    void empty_rows_until(int y) {
        if (next_ >= y) return;
        std::fill(row_.begin(), row_.end(), 0.f);
        while (next_ < y) emit();
    }
    void emit() {
        const DitherOrigin at{frame_.x0, next_};
        encoder_.encode(row_.data(), row_.size() / 4, samples_.data(), dither_ ? &at : nullptr);
        writer_->write_row(samples_.data());
        ++next_;
    }

    Box frame_;
    SampleEncoder encoder_;
    bool dither_;  // OutputPlan::dither: GL_DITHER's ordered dither (dither.h)
    std::unique_ptr<RowWriter> writer_;
    std::vector<float> row_;
    std::vector<std::uint8_t> samples_;
    int next_;
    std::vector<std::size_t> near_;
};

// The rectangle a PNG or JPEG of this image stores: the display window (these formats have
// no data window), or the data window, or one pixel at the origin when both are empty.
Box stored_frame(const Box& display, const Box& data) {
    if (!display.empty()) return display;
    return data.empty() ? Box{0, 0, 1, 1} : data;
}

std::unique_ptr<RowWriter> open_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file) {
    // A row of floats and one of samples: both writers, libspng and libjpeg, take rows.
    const std::string what = "a row of " + std::to_string(frame.width()) + " pixels for " + plan.path;
    reserve_memory(checked_mul(std::size_t(frame.width()), std::size_t(24), what), what);
    return plan.ext == "png" ? open_png_writer(plan, frame, file) : open_jpeg_writer(plan, frame, file);
}

class CodecSink : public BandSink {
  public:
    CodecSink(const OutputPlan& plan, const Box& frame)
        : file_(plan.path), rows_(plan, frame, open_writer(plan, frame, file_)) {}
    void write(const Image& band) override { rows_.write(band); }
    void write_exact(const Image& band, ExactPixels& exact) override { rows_.write(band, &exact); }
    void commit() override {
        rows_.finish();
        file_.commit();
    }

  private:
    AtomicFile file_;  // declared first: the writer is destroyed (and stops writing) first
    FrameRows rows_;
};

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    if (!ext.empty()) ext.erase(0, 1);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

}  // namespace

Codec sniff_codec(const std::string& path) {
    unsigned char head[8] = {};
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return Codec::None;
    const std::size_t n = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n == 8 && std::memcmp(head, png, 8) == 0) return Codec::Png;
    if (n >= 3 && head[0] == 0xff && head[1] == 0xd8 && head[2] == 0xff) return Codec::Jpeg;
    return Codec::None;
}

std::unique_ptr<BandSource> open_codec_source(const std::string& path, const ReadOptions& options,
                                              ReadReport* report) {
    switch (sniff_codec(path)) {
        case Codec::Png: return open_png_source(path, options, report);
        case Codec::Jpeg: return open_jpeg_source(path, options, report);
        case Codec::None: break;
    }
    return nullptr;
}

std::optional<Image> read_codec(const std::string& path, const ReadOptions& options, ReadReport& report) {
    std::unique_ptr<BandSource> source = open_codec_source(path, options, &report);
    if (!source) return std::nullopt;
    Image img(source->display(), source->data(), Init::Uninitialized);
    source->read(img);
    return img;
}

bool codec_writes(const std::string& ext) { return ext == "png" || ext == "jpg" || ext == "jpeg"; }

int codec_channels(const std::string& ext) { return ext == "png" ? 4 : 3; }

std::unique_ptr<BandSink> open_codec_sink(const std::string& path, const Box& display, const Box& data,
                                          const WriteOptions& options) {
    if (!codec_writes(lower_extension(path))) return nullptr;
    // A result that may be written RGB or grey (no input had alpha, or every input was grey:
    // fit_channels in output_plan.cpp) is known only once its whole frame is seen, so such an
    // output is written whole rather than streamed, and keeps the channels its inputs had.
    if (!options.force_rgba && (!options.inputs_alpha || options.inputs_grey)) return nullptr;
    return std::make_unique<CodecSink>(plan_output(path, options), stored_frame(display, data));
}

void write_codec(const Image& image, const OutputPlan& plan, AtomicFile& file, WriteReport& report) {
    report.channels = plan.channels;
    FrameRows rows(plan, stored_frame(image.display(), image.data()),
                   open_writer(plan, stored_frame(image.display(), image.data()), file));
    rows.write(image);
    rows.finish();
    report.clamped = rows.clamped();
}

}  // namespace comp::detail

// comp — JPEG through libjpeg-turbo's TurboJPEG API (codec8.h says what this path takes).
//
// TurboJPEG decodes and encodes whole images, so the source holds the decoded file in 8 bits
// (3 bytes a pixel, a sixth of the float image) and serves float bands from it; the writer
// collects the frame in 8 bits and compresses it on finish(). Decoding happens on the first
// band, so several inputs decode at once when the band loop reads them in parallel.
#include <turbojpeg.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "codec8.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "pages.h"

namespace comp::detail {
namespace {

struct TjFree {
    void operator()(void* h) const { tjDestroy(h); }
};
using TjPtr = std::unique_ptr<void, TjFree>;

[[noreturn]] void fail(const std::string& path, const std::string& what, tjhandle h) {
    throw IoError(path, "JPEG: " + what + ": " + tjGetErrorStr2(h));
}

PageBytes file_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path, "cannot open: " + std::string(std::strerror(errno)));
    const std::streamoff size = in.tellg();
    reserve_memory(std::size_t(size), "the JPEG file " + path);
    PageBytes bytes(static_cast<std::size_t>(size));
    in.seekg(0);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) throw IoError(path, "cannot read the file");
    return bytes;
}

class JpegSource : public BandSource {
  public:
    JpegSource(std::string path, PageBytes bytes, TjPtr tj, int width, int height, int channels,
               const std::string& colorspace)
        : path_(std::move(path)),
          bytes_(std::move(bytes)),
          tj_(std::move(tj)),
          data_{0, 0, width, height},
          channels_(channels),
          decoder_(colorspace, 8) {}
    Box display() const override { return data_; }
    Box data() const override { return data_; }
    void read(Image& band) override {
        if (pixels_.empty()) decode();
        const std::size_t row = std::size_t(data_.width()) * channels_;
        for (int y = band.data().y0; y < band.data().y1; ++y)
            decoder_.decode(pixels_.data() + std::size_t(y - data_.y0) * row, channels_, std::size_t(data_.width()),
                            band.row(y));
    }
    std::size_t resident_bytes() const override { return bytes_.size() + std::size_t(data_.area()) * channels_; }

  private:
    void decode() {
        pixels_ = PageBytes(std::size_t(data_.area()) * channels_);
        // Flags 0: accurate integer DCT and smooth upsampling, libjpeg's defaults, as
        // OpenImageIO reads. A warning (a truncated file) fails too: no made-up pixels.
        if (tjDecompress2(tj_.get(), bytes_.data(), bytes_.size(), pixels_.data(), data_.width(), 0, data_.height(),
                          channels_ == 1 ? TJPF_GRAY : TJPF_RGB, TJFLAG_STOPONWARNING) != 0)
            fail(path_, "cannot decode", tj_.get());
        bytes_ = {};
    }

    std::string path_;
    PageBytes bytes_, pixels_;  // the file, then the decoded frame (pages.h: huge pages)
    TjPtr tj_;
    Box data_;
    int channels_;
    SampleDecoder decoder_;
};

int subsampling(const OutputPlan& plan) {
    if (plan.subsampling.empty() || plan.subsampling == "420") return TJSAMP_420;
    if (plan.subsampling == "422") return TJSAMP_422;
    if (plan.subsampling == "444") return TJSAMP_444;
    throw IoError(plan.path, "unknown JPEG subsampling '" + plan.subsampling + "' (known: 444, 422, 420)");
}

class JpegWriter : public RowWriter {
  public:
    JpegWriter(const OutputPlan& plan, const Box& frame, AtomicFile& file)
        : path_(plan.path), file_(file), width_(frame.width()), height_(frame.height()),
          quality_(plan.quality), subsampling_(subsampling(plan)) {
        if (plan.type != DataType::UInt8) throw IoError(path_, "JPEG stores 8-bit values; use data type uint8");
        if (quality_ < 1 || quality_ > 100)
            throw IoError(path_, "JPEG quality " + std::to_string(quality_) + " is not between 1 and 100");
        const std::string what = "a " + std::to_string(width_) + " x " + std::to_string(height_) + " JPEG";
        reserve_memory(checked_mul(checked_mul(std::size_t(width_), std::size_t(height_), what), std::size_t(3), what),
                       what);
        pixels_ = PageBytes(std::size_t(width_) * height_ * 3);
    }
    void write_row(const void* samples) override {
        const std::size_t row = std::size_t(width_) * 3;
        if (filled_ + row > pixels_.size()) throw IoError(path_, "JPEG writer: more rows than the frame has");
        std::memcpy(pixels_.data() + filled_, samples, row);
        filled_ += row;
    }
    void finish() override {
        if (filled_ != pixels_.size()) throw IoError(path_, "JPEG writer: the frame's rows were not all written");
        TjPtr tj(tjInitCompress());
        if (!tj) throw IoError(path_, "JPEG: cannot start the encoder");
        unsigned char* jpeg = nullptr;
        unsigned long size = 0;
        if (tjCompress2(tj.get(), pixels_.data(), width_, 0, height_, TJPF_RGB, &jpeg, &size, subsampling_, quality_,
                        0) != 0) {
            tjFree(jpeg);
            fail(path_, "cannot encode", tj.get());
        }
        file_.write(jpeg, size);
        tjFree(jpeg);
    }

  private:
    std::string path_;
    AtomicFile& file_;
    int width_, height_, quality_, subsampling_;
    PageBytes pixels_;  // the whole frame, as TurboJPEG encodes it (pages.h: huge pages)
    std::size_t filled_ = 0;
};

}  // namespace

std::unique_ptr<BandSource> open_jpeg_source(const std::string& path, const ReadOptions& options,
                                             ReadReport* report) {
    PageBytes bytes = file_bytes(path);
    TjPtr tj(tjInitDecompress());
    if (!tj) throw IoError(path, "JPEG: cannot start the decoder");
    int width = 0, height = 0, subsamp = 0, space = 0;
    if (tjDecompressHeader3(tj.get(), bytes.data(), bytes.size(), &width, &height, &subsamp, &space) != 0)
        fail(path, "cannot read the header", tj.get());
    if (space == TJCS_CMYK || space == TJCS_YCCK) return nullptr;  // OpenImageIO reads those
    const int channels = space == TJCS_GRAY ? 1 : 3;
    const std::string what = "a " + std::to_string(width) + " x " + std::to_string(height) + " JPEG";
    reserve_memory(checked_mul(checked_mul(std::size_t(width), std::size_t(height), what), std::size_t(channels), what),
                   what);
    const std::string colorspace = colorspace_for(path, options.colorspace, false);
    if (report) {
        *report = ReadReport{};
        report->channels = channels == 1 ? std::vector<std::string>{"Y"} : std::vector<std::string>{"R", "G", "B"};
        report->colorspace = colorspace;
        report->colour_channels = channels;
        report->data_type = "uint8";
    }
    return std::make_unique<JpegSource>(path, std::move(bytes), std::move(tj), width, height, channels, colorspace);
}

std::unique_ptr<RowWriter> open_jpeg_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file) {
    return std::make_unique<JpegWriter>(plan, frame, file);
}

}  // namespace comp::detail

// comp — PNG and JPEG without OpenImageIO: which files and outputs take the path, and the
// rows of the frame a PNG or JPEG stores (codec8.h).
#include "codec8.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <cctype>
#include <filesystem>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <vector>

#include "comp/error.h"
#include "comp/limits.h"
#include "pages.h"

namespace comp::detail {
namespace {

// Hands encoded rows to a RowWriter on a thread of its own, so that compressing them (zlib,
// libjpeg: serial within a file) overlaps the decoding and compositing of the next band. At
// most two blocks wait; an error the writer throws comes back from the next push() or
// finish(). Destroyed without finish(), it stops after the block in hand.
class RowPipe {
  public:
    RowPipe(std::unique_ptr<RowWriter> writer, std::size_t row_bytes)
        : writer_(std::move(writer)), row_bytes_(row_bytes), thread_([this] { run(); }) {}
    ~RowPipe() {
        {
            std::lock_guard lock(mutex_);
            stop_ = true;
        }
        changed_.notify_all();
        thread_.join();
    }
    // A block for `rows` rows: one the writer has finished with when there is one (fresh
    // pages cost a fault each on first touch), else a new one.
    std::vector<std::uint8_t> block(int rows) {
        std::vector<std::uint8_t> b;
        {
            std::lock_guard lock(mutex_);
            if (!spare_.empty()) {
                b = std::move(spare_.back());
                spare_.pop_back();
            }
        }
        b.resize(std::size_t(rows) * row_bytes_);
        return b;
    }
    // Rows, top to bottom, row_bytes each.
    void push(std::vector<std::uint8_t> rows) {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [&] { return blocks_.size() < 2 || error_; });
        rethrow();
        blocks_.push_back(std::move(rows));
        changed_.notify_all();
    }
    void finish() {
        {
            std::unique_lock lock(mutex_);
            changed_.wait(lock, [&] { return (blocks_.empty() && !busy_) || error_; });
            rethrow();
        }
        writer_->finish();
    }

  private:
    void rethrow() {
        if (error_) std::rethrow_exception(error_);
    }
    void run() {
        std::unique_lock lock(mutex_);
        for (;;) {
            changed_.wait(lock, [&] { return !blocks_.empty() || stop_; });
            if (stop_ || error_) return;
            std::vector<std::uint8_t> rows = std::move(blocks_.front());
            blocks_.pop_front();
            busy_ = true;
            lock.unlock();
            std::exception_ptr failed;
            try {
                for (std::size_t at = 0; at < rows.size(); at += row_bytes_) writer_->write_row(rows.data() + at);
            } catch (...) {
                failed = std::current_exception();
            }
            lock.lock();
            busy_ = false;
            error_ = failed;
            spare_.push_back(std::move(rows));
            changed_.notify_all();
            if (error_) return;
        }
    }

    std::unique_ptr<RowWriter> writer_;
    std::size_t row_bytes_;
    std::mutex mutex_;
    std::condition_variable changed_;
    std::deque<std::vector<std::uint8_t>> blocks_;
    std::vector<std::vector<std::uint8_t>> spare_;  // blocks written, for block() to hand out again
    bool busy_ = false, stop_ = false;
    std::exception_ptr error_;
    std::thread thread_;  // last: starts once the rest is built
};

// What one thread needs to encode rows: its own encoder (SampleEncoder keeps a scratch row).
struct RowEncoder {
    SampleEncoder encoder;
    std::vector<float> row;
    std::vector<int> near;        // the near-tie pixels of a row, as x in the frame
    std::vector<double> values;   // their exact values
};

// Turns bands over the data window into the rows of `frame` a PNG or JPEG stores: rows and
// columns of the frame outside the data window are (0,0,0,0), data outside the frame is not
// stored, as the OpenImageIO path does. Each row is encoded by the policy (SampleEncoder),
// the rows of a band on every core, and compressed on a thread of its own (RowPipe).
class FrameRows {
  public:
    FrameRows(const OutputPlan& plan, const Box& frame, std::unique_ptr<RowWriter> writer)
        : frame_(frame),
          dither_(plan.dither),
          row_bytes_(row_bytes(plan, frame.width(), plan.channels)),
          prototype_{SampleEncoder(plan.colorspace, plan.type, plan.channels), {}, {}, {}},
          encoders_([this] { return prototype_; }),
          pipe_(std::move(writer), row_bytes_),
          next_(frame.y0) {}

    // With `exact`, the pixels whose float values lie within its error bound of a rounding
    // threshold are encoded again from their exact composite, so that every byte is the
    // correctly rounded one (docs/numerical-policy.md, "Correctly rounded 8-bit output").
    void write(const Image& band, ExactPixels* exact = nullptr) {
        const Box& b = band.data();
        // A dithered output is not meant to be correctly rounded: its noise is the point.
        if (!prototype_.encoder.rounds_exactly() || dither_) exact = nullptr;
        const int y1 = std::min(b.y1, frame_.y1);
        for (int y0 = std::max(b.y0, frame_.y0); y0 < y1; y0 += block_rows) {
            empty_rows_until(y0);
            const int n = std::min(block_rows, y1 - y0);
            std::vector<std::uint8_t> rows = pipe_.block(n);
            // Rows apart: each writes its own samples. Dithered rows are encoded one by one.
            auto encode = [&](int y) {
                RowEncoder& e = encoders_.local();
                load_row(band, y, e.row);
                std::uint8_t* samples = rows.data() + std::size_t(y - y0) * row_bytes_;
                const DitherOrigin at{frame_.x0, y};
                e.encoder.encode(e.row.data(), e.row.size() / 4, samples, dither_ ? &at : nullptr);
                if (exact && intersects(band.data(), y)) refine(e, *exact, y, samples);
            };
            if (dither_) for (int y = y0; y < y0 + n; ++y) encode(y);
            else tbb::parallel_for(y0, y0 + n, encode);
            pipe_.push(std::move(rows));
            next_ = y0 + n;
        }
    }

    void finish() {
        empty_rows_until(frame_.y1);
        pipe_.finish();
    }
    std::int64_t clamped() const {
        std::int64_t n = 0;
        for (const RowEncoder& e : encoders_) n += e.encoder.clamped();
        return n;
    }

  private:
    static constexpr int block_rows = 32;  // rows handed to the compressing thread at once

    bool intersects(const Box& data, int y) const {
        return !intersect(Box{frame_.x0, y, frame_.x1, y + 1}, data).empty();
    }
    // Row y of the frame, from the band (zero outside it).
    void load_row(const Image& band, int y, std::vector<float>& row) const {
        row.assign(std::size_t(frame_.width()) * 4, 0.f);
        const Box inside = intersect(Box{frame_.x0, y, frame_.x1, y + 1}, band.data());
        if (!inside.empty())
            std::memcpy(row.data() + std::size_t(inside.x0 - frame_.x0) * 4, band.pixel(inside.x0, y),
                        std::size_t(inside.width()) * 16);
    }
    // The row's near-tie pixels, evaluated together as one compact span of the exact program.
    void refine(RowEncoder& e, ExactPixels& exact, int y, std::uint8_t* samples) const {
        e.near.clear();
        const std::size_t pixels = e.row.size() / 4, channels = row_bytes_ / pixels;
        e.encoder.near_ties(e.row.data(), pixels, samples, exact.error_terms(), e.near);
        if (e.near.empty()) return;
        for (int& x : e.near) x += frame_.x0;
        e.values.resize(e.near.size() * 4);
        exact.values(y, e.near.data(), e.near.size(), e.values.data());
        for (std::size_t j = 0; j < e.near.size(); ++j)
            e.encoder.encode_exact(e.values.data() + 4 * j, samples + std::size_t(e.near[j] - frame_.x0) * channels);
    }
    // Rows of the frame above y that no band covered: (0,0,0,0), dithered like any other.
    void empty_rows_until(int y) {
        while (next_ < y) {
            const int n = std::min(block_rows, y - next_);
            std::vector<std::uint8_t> rows = pipe_.block(n);
            RowEncoder& e = encoders_.local();
            e.row.assign(std::size_t(frame_.width()) * 4, 0.f);
            for (int i = 0; i < n; ++i) {
                const DitherOrigin at{frame_.x0, next_ + i};
                e.encoder.encode(e.row.data(), e.row.size() / 4, rows.data() + std::size_t(i) * row_bytes_,
                                 dither_ ? &at : nullptr);
            }
            pipe_.push(std::move(rows));
            next_ += n;
        }
    }

    Box frame_;
    bool dither_;  // OutputPlan::dither: GL_DITHER's ordered dither (dither.h)
    std::size_t row_bytes_;
    RowEncoder prototype_;
    tbb::enumerable_thread_specific<RowEncoder> encoders_;
    RowPipe pipe_;
    int next_;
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

// What the file loses is said as write() says it: values outside [0, 1] that the integer
// type clamped are counted while encoding, reported once all are written, and with --strict
// refused at commit, which then publishes nothing.
class CodecSink : public BandSink {
  public:
    CodecSink(const OutputPlan& plan, const Box& frame)
        : plan_(plan), file_(plan.path), rows_(plan, frame, open_writer(plan, frame, file_)) {
        report_.data_type = data_type_name(plan.type);
        report_.channels = plan.channels;
        report_.type_note = plan.type_note;
    }
    void write(const Image& band) override { rows_.write(band); }
    void write_exact(const Image& band, ExactPixels& exact) override { rows_.write(band, &exact); }
    void commit() override {
        rows_.finish();
        report_.clamped = rows_.clamped();
        refuse_losses(plan_, report_);  // --strict: the temporary is removed
        file_.commit();
    }
    WriteReport report() const override { return report_; }

  private:
    OutputPlan plan_;
    WriteReport report_;
    AtomicFile file_;  // declared before the rows: the writer is destroyed (and stops writing) first
    FrameRows rows_;
};

// A PNG none of whose inputs had alpha drops its alpha when that is 1 over the whole frame
// (fit_channels), known only after the last band. The bands are encoded as they come, as
// RGBA, and kept (4 bytes a pixel, not 16 of floats, in fresh pages advised huge); alpha is
// checked on the floats. While it is 1 everywhere so far, each row also goes, without its
// alpha, to an RGB writer of its own temporary, compressed as the next bands composite: at
// commit that file is published, or, when some alpha was not 1, it is dropped and the kept
// rows are written as RGBA. Either way the bytes write() of the whole image writes, whose
// RGB encoding of an opaque pixel is its RGBA's colour.
class AlphaDecidedAtCommitSink : public BandSink {
  public:
    AlphaDecidedAtCommitSink(const OutputPlan& plan, const Box& frame, const Box& data);
    void write(const Image& band) override {
        note_alpha(band);
        rows_.write(band);
    }
    void write_exact(const Image& band, ExactPixels& exact) override {
        note_alpha(band);
        rows_.write(band, &exact);
    }
    void commit() override;
    std::size_t resident_bytes() const override { return kept_.size(); }
    WriteReport report() const override { return report_; }

  private:
    // The RowWriter FrameRows hands every encoded RGBA row to (on its compressing thread).
    class Rows : public RowWriter {
      public:
        explicit Rows(AlphaDecidedAtCommitSink& sink) : sink_(sink) {}
        void write_row(const void* samples) override { sink_.keep_row(static_cast<const unsigned char*>(samples)); }
        void finish() override {}

      private:
        AlphaDecidedAtCommitSink& sink_;
    };

    std::size_t row_bytes(int channels) const { return detail::row_bytes(plan_, frame_.width(), channels); }
    void note_alpha(const Image& band);
    void keep_row(const unsigned char* rgba);
    void without_alpha(const unsigned char* rgba, unsigned char* rgb) const;

    OutputPlan plan_;  // RGBA, as the rows are encoded
    Box frame_;
    std::atomic<bool> opaque_;  // alpha 1 at every pixel of the frame so far
    WriteReport report_;
    PageBytes kept_;            // the encoded RGBA rows
    std::size_t kept_bytes_ = 0;
    std::vector<unsigned char> rgb_row_;
    // Declared before the writers, which are destroyed (and stop writing) first. One
    // temporary at a time: the RGB guess's while it holds, else the RGBA file's.
    std::unique_ptr<AtomicFile> file_;      // RGBA
    std::unique_ptr<AtomicFile> rgb_file_;  // the RGB guess; null once dropped
    std::unique_ptr<RowWriter> rgb_writer_;
    bool rgb_complete_ = true;  // every row so far went to rgb_writer_
    FrameRows rows_;
};

AlphaDecidedAtCommitSink::AlphaDecidedAtCommitSink(const OutputPlan& plan, const Box& frame, const Box& data)
    : plan_(plan), frame_(frame), opaque_(data.contains(frame) && !frame.empty()),
      rows_(plan, frame, std::make_unique<Rows>(*this)) {
    const std::string what = std::to_string(frame.width()) + " x " + std::to_string(frame.height()) +
                             " encoded pixels for " + plan.path;
    const std::size_t bytes = checked_mul(row_bytes(4), std::size_t(frame.height()), what);
    reserve_memory(bytes, what);
    kept_ = PageBytes(bytes);
    rgb_row_.resize(row_bytes(3));
    if (opaque_) {
        OutputPlan rgb = plan;
        rgb.channels = 3;
        rgb_file_ = std::make_unique<AtomicFile>(plan.path);
        rgb_writer_ = open_writer(rgb, frame, *rgb_file_);
    } else {
        file_ = std::make_unique<AtomicFile>(plan.path);
    }
    report_.data_type = data_type_name(plan.type);
    report_.type_note = plan.type_note;
}

// Alpha exactly 1 at every pixel of the frame the band holds (rows outside the data window,
// or columns of the frame it lacks, are (0,0,0,0): opaque_ started false then).
void AlphaDecidedAtCommitSink::note_alpha(const Image& band) {
    // Before the band's rows are encoded: once false, they never reach the RGB writer.
    if (opaque_ && !alpha_is_one(band, intersect(band.data(), frame_))) opaque_ = false;
}

void AlphaDecidedAtCommitSink::keep_row(const unsigned char* rgba) {
    const std::size_t n = row_bytes(4);
    if (kept_bytes_ + n > kept_.size()) throw Error(plan_.path + ": more rows than the frame has");
    std::memcpy(kept_.data() + kept_bytes_, rgba, n);
    kept_bytes_ += n;
    if (!rgb_writer_ || !rgb_complete_) return;
    if (!opaque_) {
        rgb_complete_ = false;
        return;
    }
    without_alpha(rgba, rgb_row_.data());
    rgb_writer_->write_row(rgb_row_.data());
}

void AlphaDecidedAtCommitSink::without_alpha(const unsigned char* rgba, unsigned char* rgb) const {
    const std::size_t sample = detail::row_bytes(plan_, 1, 1);  // bytes per sample
    for (std::size_t x = 0; x < std::size_t(frame_.width()); ++x)
        std::memcpy(rgb + x * 3 * sample, rgba + x * 4 * sample, 3 * sample);
}

void AlphaDecidedAtCommitSink::commit() {
    rows_.finish();  // every row kept (and, while opaque, written as RGB)
    const bool rgb = opaque_ && rgb_writer_ && rgb_complete_;
    report_.channels = rgb ? 3 : 4;
    report_.clamped = rows_.clamped();
    refuse_losses(plan_, report_);  // --strict: the temporaries are removed
    if (rgb) {
        rgb_writer_->finish();
        rgb_file_->commit();
        return;
    }
    rgb_writer_.reset();
    rgb_file_.reset();  // the guess is removed
    if (!file_) file_ = std::make_unique<AtomicFile>(plan_.path);
    std::unique_ptr<RowWriter> writer = open_writer(plan_, frame_, *file_);
    for (std::size_t at = 0; at < kept_bytes_; at += row_bytes(4)) writer->write_row(kept_.data() + at);
    writer->finish();
    file_->commit();
}

class RowSink : public BandSink {
  public:
    RowSink(const OutputPlan& plan, const Box& frame, std::unique_ptr<RowWriter> writer)
        : rows_(plan, frame, std::move(writer)) {}
    void write(const Image& band) override { rows_.write(band); }
    void write_exact(const Image& band, ExactPixels& exact) override { rows_.write(band, &exact); }
    void commit() override { rows_.finish(); }

  private:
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
    const std::string ext = lower_extension(path);
    if (!codec_writes(ext)) return nullptr;
    // Whether a result is written grey (every input was grey: fit_channels in output_plan.cpp)
    // or a PNG without alpha (no input had alpha) is known only once its whole frame is seen:
    // grey is collected whole and written so; the alpha is decided at commit from the bands
    // kept encoded (AlphaDecidedAtCommitSink). A JPEG stores no alpha: its channels never
    // wait for alpha.
    if (!options.force_rgba && options.inputs_grey) return nullptr;  // grey: OpenImageIO writes it, whole
    const OutputPlan plan = plan_output(path, options);
    if (!options.force_rgba && codec_channels(ext) == 4 && !options.inputs_alpha)
        return std::make_unique<AlphaDecidedAtCommitSink>(plan, stored_frame(display, data), data);
    return std::make_unique<CodecSink>(plan, stored_frame(display, data));
}

std::unique_ptr<BandSink> open_row_sink(const OutputPlan& plan, const Box& frame, std::unique_ptr<RowWriter> writer) {
    return std::make_unique<RowSink>(plan, frame, std::move(writer));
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

// comp — the band loop of streaming evaluation, and the generic sources and sinks.
#include "comp/stream.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "codec8.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "comp/pass_through.h"
#include "output_plan.h"
#include "program.h"

namespace comp {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The sink's calls on a thread of their own, one band behind the band loop: writing band k
// (an EXR's planar conversion, the write syscalls) overlaps reading and compositing band
// k + 1. One band is in flight at a time, so two output bands alternate. Every call of the
// sink, commit included, is made on the writer's thread (a ZIP sink's task group must be
// waited for on the thread that started it). An error in the sink is rethrown to the band
// loop at its next hand-over; an error in the band loop stops the writer without a commit.
class BackgroundWriter {
  public:
    explicit BackgroundWriter(BandSink& sink) : sink_(sink), thread_([this] { run(); }) {}
    ~BackgroundWriter() {
        {
            std::lock_guard lock(mutex_);
            stop_ = true;
        }
        changed_.notify_all();
        thread_.join();
    }
    BackgroundWriter(const BackgroundWriter&) = delete;
    BackgroundWriter& operator=(const BackgroundWriter&) = delete;

    // Waits for the band handed over before, then hands over `band` (which must stay as it
    // is until the next call to write() or commit() returns).
    void write(const Image& band) {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [&] { return !pending_ || error_; });
        rethrow_error();
        pending_ = &band;
        changed_.notify_all();
    }
    // Waits for the last band, then commits on the writer's thread.
    void commit() {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [&] { return !pending_ || error_; });
        rethrow_error();
        commit_ = true;
        changed_.notify_all();
        changed_.wait(lock, [&] { return committed_ || error_; });
        rethrow_error();
    }
    double busy_seconds() const { return busy_; }

  private:
    void rethrow_error() const {  // with the lock held
        if (error_) std::rethrow_exception(error_);
    }
    void run() {
        std::unique_lock lock(mutex_);
        for (;;) {
            changed_.wait(lock, [&] { return stop_ || pending_ || (commit_ && !committed_); });
            if (stop_) return;
            const Image* band = pending_;
            lock.unlock();
            const auto t0 = std::chrono::steady_clock::now();
            std::exception_ptr error;
            try {
                if (band) sink_.write(*band);
                else sink_.commit();
            } catch (...) {
                error = std::current_exception();
            }
            busy_ += seconds_since(t0);
            lock.lock();
            if (band) pending_ = nullptr;
            else committed_ = true;
            if (error) error_ = error;
            changed_.notify_all();
            if (error) return;
        }
    }

    BandSink& sink_;
    std::mutex mutex_;
    std::condition_variable changed_;
    const Image* pending_ = nullptr;  // handed over, not yet written
    bool commit_ = false, committed_ = false, stop_ = false;
    std::exception_ptr error_;
    double busy_ = 0;  // written by the writer's thread only, read after commit()
    std::thread thread_;  // last: started once everything above exists
};

// Collects the bands into one image and writes it with comp::write on commit: the path for
// formats that are not written band by band. comp::write does the temporary-and-rename.
class ImageSink : public BandSink {
  public:
    ImageSink(std::string path, const Box& display, const Box& data, WriteOptions options)
        : path_(std::move(path)), image_(display, data, Init::Uninitialized), options_(std::move(options)) {}
    void write(const Image& band) override {
        for (int y = band.data().y0; y < band.data().y1; ++y)
            std::memcpy(image_.pixel(band.data().x0, y), band.row(y), std::size_t(band.data().width()) * 16);
    }
    void commit() override { comp::write(image_, path_, options_, report_); }
    std::size_t resident_bytes() const override { return image_.pixel_count() * 16; }
    WriteReport report() const override { return report_; }

  private:
    std::string path_;
    Image image_;
    WriteOptions options_;
    WriteReport report_;
};

// A sink for a format that stores colour and alpha only: its report says which of the
// result's Z and other channels the file leaves out (WriteReport::dropped).
class ChannelNoteSink : public BandSink {
  public:
    ChannelNoteSink(std::unique_ptr<BandSink> sink, std::string path, OtherChannels other)
        : sink_(std::move(sink)), path_(std::move(path)), other_(std::move(other)) {}
    void write(const Image& band) override {
        depth_ = depth_ || band.has_depth();
        sink_->write(band);
    }
    void write_exact(const Image& band, ExactPixels& exact) override {
        depth_ = depth_ || band.has_depth();
        sink_->write_exact(band, exact);
    }
    void commit() override { sink_->commit(); }
    std::size_t resident_bytes() const override { return sink_->resident_bytes(); }
    bool writes_in_background() const override { return sink_->writes_in_background(); }
    WriteReport report() const override {
        WriteReport r = sink_->report();
        r.dropped = detail::dropped_channels(path_, depth_, other_);
        return r;
    }

  private:
    std::unique_ptr<BandSink> sink_;
    std::string path_;
    OtherChannels other_;
    bool depth_ = false;
};

// Throws LimitError when an output's data window has more pixels than max_output_pixels():
// refused before a band is read, since walking its rows would take hours and the file
// itself would not fit any disk (the union of two far-apart layers).
void check_output_pixels(const Box& data) {
    const std::int64_t limit = max_output_pixels();
    if (data.area() <= limit) return;
    throw LimitError("the result's data window " + to_string(data) + " is " + std::to_string(data.width()) + " x " +
                     std::to_string(data.height()) + " pixels, more than the limit of " + std::to_string(limit) +
                     " output pixels (raise it with COMP_MAX_OUTPUT_PIXELS)");
}

// The rows of `in` that the band [y0, y1) of root reads: what the Graph's input nodes
// reading its band buffer need, moved back by their offsets (translate), at the source's full
// width. Empty when the band reads none of it.
Box band_rows_read(const Graph& graph, NodeId root, const StreamInput& in, const Box& extent, int y0, int y1) {
    const Box d = in.source->data();
    const Box r = graph.read_region(root, *in.band, Box{extent.x0, y0, extent.x1, y1});
    return intersect(d, Box{d.x0, r.y0, d.x1, r.y1});
}

// The band buffers stream() will hold at once (one band per input, as tall as its tallest
// band: an input read at several vertical offsets needs them all, and the output band),
// held to the memory budget before the first is allocated.
// Returns the bytes reserved.
std::size_t reserve_band_buffers(const Graph& graph, NodeId root, const std::vector<StreamInput>& inputs, int band_rows) {
    const Box extent = graph.extent(root);
    const std::string what = "bands of " + std::to_string(band_rows) + " rows for a result " +
                             std::to_string(extent.width()) + " pixels wide";
    std::size_t pixels = checked_mul(std::size_t(extent.width()), std::size_t(band_rows), what);
    for (const StreamInput& in : inputs) {
        std::size_t rows = 0;
        for (int y0 = extent.y0; y0 < extent.y1; y0 += band_rows)
            rows = std::max(rows, std::size_t(band_rows_read(graph, root, in, extent, y0,
                                                             std::min(y0 + band_rows, extent.y1)).height()));
        pixels = checked_add(pixels, checked_mul(std::size_t(in.source->data().width()), rows, what), what);
    }
    const std::size_t bytes = checked_mul(pixels, std::size_t(16), what);
    reserve_memory(bytes, what);
    return bytes;
}

// The exact composite of the result at a pixel, for sinks that round to 8 bits: the Graph's
// program compiled in Float64, each input read through its source's exact values. Usable
// only when every input the program reads is a streamed band whose source has them (a
// render, an image in memory or a resample has none: its floats are all there is, and no
// bound on them is known).
class StreamExact : public ExactPixels {
  public:
    StreamExact(const Graph& graph, NodeId root, const std::vector<StreamInput>& inputs) {
        EvalOptions wide;
        wide.precision = Precision::Float64;
        program_ = detail::compile(graph, root, 1, wide);
        std::vector<double> input_error(program_.steps.size(), 0);
        std::vector<std::optional<ErrorTerms>> input_terms(program_.steps.size());
        exact_.resize(program_.steps.size(), nullptr);
        for (std::size_t i = 0; i < program_.steps.size(); ++i) {
            const detail::Step& s = program_.steps[i];
            if (s.kind != detail::NodeKind::Input) continue;
            for (const StreamInput& in : inputs)
                if (in.band == s.image) exact_[i] = in.source->exact_values();
            input_error[i] = exact_[i] ? exact_[i]->error() : -1;
            if (exact_[i]) input_terms[i] = exact_[i]->error_terms();
        }
        error_ = detail::error_bound(program_, input_error);
        terms_ = detail::error_terms(program_, input_terms).value_or(ErrorTerms{0, 0, error_, 0, error_});
    }
    bool usable() const { return std::isfinite(error_); }
    double error() const override { return error_; }
    ErrorTerms error_terms() const override { return terms_; }
    void value(int x, int y, double rgba[4]) override {  // thread safe: the scratch is per thread
        thread_local std::vector<double> scratch;
        detail::evaluate_exact_pixel(program_, exact_, x, y, scratch, rgba);
    }
    void values(int y, const int* xs, std::size_t count, double* rgba) override {
        thread_local std::vector<double> scratch;
        detail::evaluate_exact_pixels(program_, exact_, y, xs, count, scratch, rgba);
    }

  private:
    detail::Program program_;
    std::vector<const ExactValues*> exact_;
    double error_ = 0;
    ErrorTerms terms_;
};

}  // namespace

std::int64_t max_output_pixels() {
    static const std::int64_t limit = limit_from_environment("COMP_MAX_OUTPUT_PIXELS", std::int64_t(1) << 32);
    return limit;
}

void ImageSource::read(Image& band) {
    const Box& b = band.data();
    if (b.empty()) return;
    if (!image_.data().contains(b)) throw Error("ImageSource: band " + to_string(b) + " is outside the image");
    for (int y = b.y0; y < b.y1; ++y) {
        std::memcpy(band.row(y), image_.pixel(b.x0, y), std::size_t(b.width()) * 16);
        if (band.has_depth() && image_.has_depth())
            std::memcpy(band.depth_row(y), image_.depth_row(y) + (b.x0 - image_.data().x0), std::size_t(b.width()) * 4);
    }
}

namespace {

// A PNG or JPEG source with what its header said (8-bit files hold no NaN or Inf, so the
// report is complete when the file is opened): the output's defaults follow it.
class DescribedSource : public BandSource {
  public:
    DescribedSource(std::unique_ptr<BandSource> source, ReadReport report)
        : source_(std::move(source)), report_(std::move(report)) {}
    Box display() const override { return source_->display(); }
    Box data() const override { return source_->data(); }
    void read(Image& band) override { source_->read(band); }
    std::size_t resident_bytes() const override { return source_->resident_bytes(); }
    ReadReport report() const override { return report_; }
    const ExactValues* exact_values() const override { return source_->exact_values(); }

  private:
    std::unique_ptr<BandSource> source_;
    ReadReport report_;
};

}  // namespace

std::unique_ptr<BandSource> open_band_source(const std::string& path, const ReadOptions& options) {
    // Before anything opens it (a FIFO would block the EXR probe); comp::read checks the
    // same for the files it reads whole.
    require_regular_file(path, "image");
    try {
        if (auto exr = open_exr_band_source(path, options)) return exr;
        ReadReport described;
        if (auto codec = detail::open_codec_source(path, options, &described))
            return std::make_unique<DescribedSource>(std::move(codec), std::move(described));
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    }
    ReadReport report;
    Image image = comp::read(path, options, report);
    return std::make_unique<ImageSource>(std::move(image), std::move(report));
}

std::unique_ptr<BandSink> open_band_sink(const std::string& path, const Box& display, const Box& data,
                                         const WriteOptions& options) {
    try {
        check_output_pixels(data);
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    }
    if (auto exr = open_exr_band_sink(path, display, data, options)) return exr;
    std::unique_ptr<BandSink> sink = detail::open_codec_sink(path, display, data, options);
    if (!sink) sink = std::make_unique<ImageSink>(path, display, data, options);
    return std::make_unique<ChannelNoteSink>(std::move(sink), path, options.other_channels);
}

StreamStats stream(const Graph& graph, NodeId root, const std::vector<StreamInput>& inputs, BandSink& sink,
                   const EvalOptions& options, int band_rows) {
    StreamStats stats;
    const Box e = graph.extent(root);
    if (band_rows <= 0) {
        // About 1 MiB per input band: small enough to stay near the caches, large enough
        // that the per-band overhead (threads, OpenEXR calls) is amortized.
        const std::size_t row_bytes = std::max<std::size_t>(1, std::size_t(std::max(1, e.width())) * 16);
        band_rows = int(std::clamp<std::size_t>((std::size_t(1) << 20) / row_bytes / 32 * 32, 32, 1024));
    }
    stats.band_rows = band_rows;
    check_output_pixels(e);
    const std::size_t band_buffer_bytes = reserve_band_buffers(graph, root, inputs, band_rows);
    Image out(graph.display(root), Box{}, Init::Uninitialized);
    // Z is carried, not composited (comp/pass_through.h): the band of the input the result
    // passes through gets a depth channel when its source has Z, and so does the output's.
    const PassThrough kept = pass_through(graph, root);
    const StreamInput* depth_from = nullptr;
    for (const StreamInput& in : inputs)
        if (in.band == kept.input && in.source->has_depth() && !kept.resampled) depth_from = &in;
    const bool depth = depth_from || carries_depth(graph, root);
    std::size_t peak_bands = 0;
    std::unique_ptr<StreamExact> exact;
    // Exact rewriting (8-bit sinks) reads the input bands the loop refills, so it stays on
    // this thread; so does everything when one thread is asked for, or when the second
    // output band would not fit the memory budget.
    const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    const bool room_for_two = band_buffer_bytes / 2 + std::size_t(e.width()) * std::size_t(band_rows) * 10 <=
                              memory_budget() / 2;  // halved: no overflow
    Image second_out(graph.display(root), Box{}, Init::Uninitialized);
    Image* band_out = &out;
    std::optional<BackgroundWriter> background;  // after the bands it writes: stopped before they go
    for (int y0 = e.y0; y0 < e.y1; y0 += band_rows) {
        const int y1 = std::min(y0 + band_rows, e.y1);
        auto t0 = std::chrono::steady_clock::now();
        std::size_t band_bytes = 0;
        for (const StreamInput& in : inputs) {
            const Box rows = band_rows_read(graph, root, in, e, y0, y1);
            in.band->reset_data_window(rows);
            if (&in == depth_from) in.band->add_depth();
            band_bytes += std::size_t(rows.width()) * std::size_t(rows.height()) * (&in == depth_from ? 20 : 16);
        }
        // Sources are independent, and a PNG decodes serially within its file: several at
        // once keep every core busy (eight PNG inputs on two cores decode two at a time).
        tbb::parallel_for(std::size_t(0), inputs.size(), [&](std::size_t i) { inputs[i].source->read(*inputs[i].band); });
        stats.read_seconds += seconds_since(t0);

        t0 = std::chrono::steady_clock::now();
        band_out->reset_data_window(Box{e.x0, y0, e.x1, y1});
        if (depth) band_out->add_depth();
        graph.evaluate_into(root, *band_out, options);
        stats.eval_seconds += seconds_since(t0);

        // After the first band: compiling reads resampled nodes, which evaluating materialized.
        // In every precision: the bound relative to each pixel's values lists few pixels (about
        // 1 % of an 8-layer chain's), recomputed together row by row (docs/numerical-policy.md).
        if (!exact) {
            exact = std::make_unique<StreamExact>(graph, root, inputs);
            if (!exact->usable() && threads > 1 && room_for_two && sink.writes_in_background() && y1 < e.y1)
                background.emplace(sink);
        }
        band_bytes += std::size_t(e.width()) * std::size_t(band_rows) * (depth ? 20 : 16) * (background ? 2 : 1);
        if (background) {
            background->write(*band_out);
            band_out = band_out == &out ? &second_out : &out;
        } else {
            t0 = std::chrono::steady_clock::now();
            if (exact->usable())
                sink.write_exact(*band_out, *exact);
            else
                sink.write(*band_out);
            stats.write_seconds += seconds_since(t0);
        }
        peak_bands = std::max(peak_bands, band_bytes);
        ++stats.bands;
    }
    std::size_t resident = 0;
    for (const StreamInput& in : inputs) resident += in.source->resident_bytes();
    if (background) {
        background->commit();
        stats.write_seconds = background->busy_seconds();
        stats.write_overlapped = true;
        resident += sink.resident_bytes();  // once the writer is done with it
    } else {
        resident += sink.resident_bytes();
        auto t0 = std::chrono::steady_clock::now();
        sink.commit();
        stats.write_seconds += seconds_since(t0);
    }
    stats.peak_bytes = peak_bands + resident;
    return stats;
}

}  // namespace comp

// comp (the command) — the frame scheduler (sequence.h).
#include "sequence.h"

#include <oneapi/tbb/info.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

namespace comp::cli {

namespace {

std::mutex log_mutex;

double mib(std::size_t bytes) { return double(bytes) / (1 << 20); }

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// A progress line rewritten in place ("\r"; trailing blanks cover a longer line before it),
// ended by a newline when `last`.
void progress_line(const char* text, bool last) {
    write_log(std::string("\r") + text + (last ? "   \n" : "   "));
}

// "comp: 12/48 frames, 3.1 frames/s, ETA 12 s", rewritten in place on a terminal.
class Progress {
  public:
    Progress(bool on, std::size_t total) : on_(on), total_(total) {}
    void frame_done() {
        ++done_;
        if (!on_) return;
        const double s = seconds_since(start_);
        const double rate = s > 0 ? double(done_) / s : 0;
        char line[160];
        std::snprintf(line, sizeof line, "comp: %zu/%zu frames, %.2f frames/s, ETA %.0f s", done_, total_, rate,
                      rate > 0 ? double(total_ - done_) / rate : 0.0);
        progress_line(line, done_ == total_);
    }
    void end() {
        if (on_ && done_ < total_) write_log("\n");  // a failed run: the next message starts a line
    }

  private:
    bool on_;
    std::size_t total_, done_ = 0;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// The seconds before a long frame's first progress line: COMP_PROGRESS_DELAY, or 1 (said
// on stderr when the variable is not a number of seconds).
double progress_delay() {
    const char* text = std::getenv("COMP_PROGRESS_DELAY");
    if (!text) return 1.0;
    char* end = nullptr;
    const double d = std::strtod(text, &end);
    if (end != text && *end == '\0' && d >= 0) return d;
    write_log(std::string("comp: COMP_PROGRESS_DELAY='") + text + "' is not a number of seconds; 1 s it is\n");
    return 1.0;
}

// band_progress_sink: counts the rows handed over; the bands follow from the first band's
// height (stream() gives every band that height but the last).
class BandProgressSink : public BandSink {
  public:
    BandProgressSink(std::unique_ptr<BandSink> sink, const Box& data)
        : sink_(std::move(sink)), rows_(std::max(0, data.height())), delay_(progress_delay()) {}
    ~BandProgressSink() override {
        if (shown_ && !ended_) write_log("\n");  // an error follows: it starts a line of its own
    }
    void write(const Image& band) override {
        sink_->write(band);
        count(band);
    }
    void write_exact(const Image& band, ExactPixels& exact) override {
        sink_->write_exact(band, exact);
        count(band);
    }
    void commit() override {
        sink_->commit();
        if (shown_) show(seconds_since(start_), true);
    }
    std::size_t resident_bytes() const override { return sink_->resident_bytes(); }
    WriteReport report() const override { return sink_->report(); }
    // It writes stderr, from whichever thread feeds it.
    bool writes_in_background() const override { return sink_->writes_in_background(); }

  private:
    void count(const Image& band) {
        band_rows_ = band_rows_ ? band_rows_ : std::max(1, band.data().height());
        done_rows_ += std::max(0, band.data().height());
        ++done_bands_;
        const double s = seconds_since(start_);
        if (s < delay_ || (shown_ && s - last_shown_ < 0.1) || done_rows_ >= rows_) return;  // the last: on commit
        show(s, false);
    }
    void show(double s, bool last) {
        const int bands = band_rows_ ? (rows_ + band_rows_ - 1) / band_rows_ : 0;
        const double part = rows_ > 0 ? double(done_rows_) / rows_ : 1.0;
        char line[160];
        if (last)
            std::snprintf(line, sizeof line, "comp: %d/%d bands (100%%), %.1f s", done_bands_, bands, s);
        else
            std::snprintf(line, sizeof line, "comp: %d/%d bands (%.0f%%), ETA %.0f s", done_bands_, bands,
                          100 * part, part > 0 ? s / part - s : 0.0);
        progress_line(line, last);
        shown_ = true;
        ended_ = last;
        last_shown_ = s;
    }

    std::unique_ptr<BandSink> sink_;
    int rows_, band_rows_ = 0, done_rows_ = 0, done_bands_ = 0;
    double delay_, last_shown_ = 0;
    bool shown_ = false, ended_ = false;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// What the frames in flight share: the next frame to start, the memory they hold, the
// first error.
struct Queue {
    const std::vector<int>& frames;
    std::size_t budget;
    std::size_t estimate;      // bytes a frame is expected to hold: the largest seen so far
    Progress& progress;
    std::size_t next = 1;      // frames[0] ran alone
    std::size_t reserved = 0;  // bytes the frames in flight were expected to hold
    int running = 0;
    std::exception_ptr error;
    std::mutex m;
    std::condition_variable cv;

    Queue(const std::vector<int>& f, std::size_t b, std::size_t e, Progress& p)
        : frames(f), budget(b), estimate(e), progress(p) {}

    // The next frame's index and the bytes reserved for it; nothing once the frames are all
    // started or one failed. Waits while the budget cannot hold one more frame (unless none
    // runs: a frame larger than the budget runs alone, and its own reserve_memory decides).
    std::optional<std::pair<std::size_t, std::size_t>> take() {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return error || next >= frames.size() || running == 0 || reserved + estimate <= budget; });
        if (error || next >= frames.size()) return std::nullopt;
        ++running;
        reserved += estimate;
        return std::make_pair(next++, estimate);
    }
    void finish(std::size_t held, std::size_t cost, std::exception_ptr e) {
        {
            std::lock_guard lock(m);
            --running;
            reserved -= held;
            estimate = std::max(estimate, cost);
            if (e && !error) error = e;
            if (!e) progress.frame_done();
        }
        cv.notify_all();
    }
};

void work(Queue& q, FrameWorker& worker, tbb::task_arena& arena) {
    while (auto job = q.take()) {
        std::size_t cost = 0;
        try {
            cost = arena.execute([&] { return worker.write_frame(q.frames[job->first]); });
        } catch (...) {
            q.finish(job->second, 0, std::current_exception());
            continue;
        }
        q.finish(job->second, cost, nullptr);
    }
}

// k: the frames that run at once after the first (the rule in sequence.h).
int frames_at_once(const SequenceOptions& o, int total_threads, std::size_t frames_left, std::size_t frame_bytes) {
    const std::size_t by_memory = std::max<std::size_t>(1, o.memory_budget / std::max<std::size_t>(1, frame_bytes));
    const int wanted = o.parallel_frames > 0 ? o.parallel_frames : total_threads;
    int k = int(std::min<std::size_t>({std::size_t(wanted), std::size_t(total_threads), frames_left, by_memory}));
    if (o.parallel_frames > 0 && k < o.parallel_frames && std::size_t(o.parallel_frames) <= frames_left) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "comp: --parallel-frames %d: running %d at once (%d threads; a frame holds %.1f MiB of a "
                      "memory budget of %.1f MiB)\n",
                      o.parallel_frames, k, total_threads, mib(frame_bytes), mib(o.memory_budget));
        write_log(line);
    }
    return std::max(1, k);
}

}  // namespace

void write_log(const std::string& text) {
    std::lock_guard lock(log_mutex);
    std::fwrite(text.data(), 1, text.size(), stderr);
    std::fflush(stderr);
}

std::unique_ptr<BandSink> band_progress_sink(std::unique_ptr<BandSink> sink, const Box& data) {
    return std::make_unique<BandProgressSink>(std::move(sink), data);
}

SequenceReport run_sequence(const std::vector<int>& frames, const SequenceOptions& o, const WorkerFactory& make_worker) {
    SequenceReport report;
    if (frames.empty()) return report;
    const int total_threads = o.threads > 0 ? o.threads : tbb::info::default_concurrency();
    Progress progress(o.progress, frames.size());
    std::unique_ptr<FrameWorker> first = make_worker(o.threads);
    try {
        report.frame_bytes = first->write_frame(frames[0]);
    } catch (...) {
        progress.end();
        throw;
    }
    progress.frame_done();
    if (frames.size() == 1) return report;

    const int k = frames_at_once(o, total_threads, frames.size() - 1, report.frame_bytes);
    const int per_frame = k == 1 ? o.threads : std::max(1, total_threads / k);
    if (o.verbose && k > 1) {
        char line[200];
        std::snprintf(line, sizeof line, "frames: %d at once, %d threads each; a frame holds %.1f MiB, budget %.1f MiB\n",
                      k, per_frame, mib(report.frame_bytes), mib(o.memory_budget));
        write_log(line);
    }
    Queue q(frames, o.memory_budget, report.frame_bytes, progress);
    std::vector<std::unique_ptr<FrameWorker>> workers;
    if (k == 1)
        workers.push_back(std::move(first));  // the sequential run keeps frame 1's caches
    else
        for (int i = 0; i < k; ++i) workers.push_back(make_worker(per_frame));
    first.reset();
    std::vector<std::unique_ptr<tbb::task_arena>> arenas;
    for (int i = 0; i < k; ++i)
        arenas.push_back(
            std::make_unique<tbb::task_arena>(k == 1 && o.threads == 0 ? int(tbb::task_arena::automatic) : per_frame));
    std::vector<std::thread> threads;
    for (int i = 1; i < k; ++i) threads.emplace_back(work, std::ref(q), std::ref(*workers[i]), std::ref(*arenas[i]));
    work(q, *workers[0], *arenas[0]);
    for (auto& t : threads) t.join();
    report.parallel = k;
    report.frame_bytes = q.estimate;
    if (q.error) {
        progress.end();
        std::rethrow_exception(q.error);
    }
    return report;
}

}  // namespace comp::cli

// comp (the command) — running a sequence's frames: k frames at once on one machine, k
// chosen from the memory budget and what a frame costs, --threads shared among them, and
// a progress line on a terminal (for the frames of a sequence, or for the bands of one long
// frame). What one frame does is the caller's (FrameWorker).
//
// The rule (docs/farm.md): frames are independent, so whole frames in parallel scale
// better than threads within a frame, whose serial parts (a PNG or JPEG codec, a render's
// set-up, opening files) do not shrink with threads. So with T threads and more than one
// frame, comp runs k = min(T, frames, budget / frame cost) frames at once, each with T / k
// threads in its own TBB arena (k x threads per frame <= T). The first frame runs alone
// with all T threads, and what it cost (band buffers, decoders, whole images, renders, as
// its plan reports them) sizes k; a later frame that costs more makes the next ones wait
// until the budget holds them. --parallel-frames N forces k (still never past the budget).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "comp/stream.h"

namespace comp::cli {

// Writes frames; one per frame in flight, never shared between threads, so what it keeps
// across frames (an Evaluator's scenes, renders and loads; whole inputs) is its own copy.
class FrameWorker {
  public:
    virtual ~FrameWorker() = default;
    // Writes frame `frame` completely (each output appears only complete: AtomicFile) and
    // returns the bytes it held at its peak as the frame's plan knows them.
    virtual std::size_t write_frame(int frame) = 0;
};

// A worker whose frames use `threads` threads (0: all).
using WorkerFactory = std::function<std::unique_ptr<FrameWorker>(int threads)>;

struct SequenceOptions {
    int threads = 0;          // --threads, the total for all frames in flight; 0: all
    int parallel_frames = 0;  // --parallel-frames; 0: chosen by the rule above
    std::size_t memory_budget = 0;
    bool progress = false;    // a progress line on stderr (a terminal, not -v)
    bool verbose = false;     // -v: say how many frames run at once
};

struct SequenceReport {
    int parallel = 1;             // frames that ran at once after the first
    std::size_t frame_bytes = 0;  // the largest frame cost seen
};

// Writes every frame, the first alone, then up to k at once. A frame that throws stops
// new frames from starting; the frames in flight finish, and the first error is rethrown.
SequenceReport run_sequence(const std::vector<int>& frames, const SequenceOptions& options,
                            const WorkerFactory& make_worker);

// Writes `text` to stderr in one piece: frames in flight do not interleave their -v lines.
void write_log(const std::string& text);

// `sink`, with a progress line on stderr for one long frame: "comp: 12/40 bands (30%), ETA
// 8 s", rewritten in place as the fused pass hands its bands over, ended by a newline once
// committed (or abandoned by an error). It starts only once the frame has taken a second
// (COMP_PROGRESS_DELAY=SECONDS sets that delay), so a quick command prints nothing. The
// caller decides that stderr is a terminal and -v is off; `data` is the sink's data window.
std::unique_ptr<BandSink> band_progress_sink(std::unique_ptr<BandSink> sink, const Box& data);

}  // namespace comp::cli

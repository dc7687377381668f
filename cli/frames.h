// comp (the command) — which frames a run processes: the --frames list as oiiotool and
// Nuke write it, and the share of it that one task of a farm's job array takes (--task).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "comp/expr/script.h"

namespace comp::cli {

// Frame numbers are 0 to 999,999,999 (nine digits: a film at 24 fps for a day runs two
// million frames), and one run processes at most 1,000,000 frames: every frame is checked
// before the first is written, so a typo like 1-1000000000 must fail now, not after
// checking a billion frames. A longer sequence is split into several runs.
constexpr int max_frame_number = 999'999'999;
constexpr int max_frames_per_run = 1'000'000;

// "N", "A-B", "A-BxS" (every S-th frame from A), and lists of them separated by commas or
// spaces: "1-48x2", "1,5,10-20". Frames in the order written; a frame listed twice, a
// range that runs backwards, a step below 1, a number past max_frame_number, or more than
// max_frames_per_run frames is a UsageError naming --frames and the text.
std::vector<int> parse_frame_list(const std::string& text);

// The frames as the shortest list parse_frame_list reads back: {1,2,3,5,7,9} -> "1-3,5-9x2".
std::string format_frame_list(const std::vector<int>& frames);

// One task of N (--task I/N, I from 1 to N, as SLURM_ARRAY_TASK_ID runs for --array=1-N).
struct Task {
    int index = 1, count = 1;
    int chunk = 0;  // frames per chunk (--chunk); 0: one chunk per task
};

// "I/N" with 1 <= I <= N <= max_frames_per_run; a UsageError naming --task otherwise.
Task parse_task(const std::string& text);

// The task's share: the frames cut, in order, into chunks of task.chunk frames, chunk c
// going to task c mod N + 1. Every frame goes to exactly one task, so two tasks of one
// array never write the same file. May be empty (more tasks than chunks).
std::vector<int> task_frames(const std::vector<int>& frames, const Task& task);

}  // namespace comp::cli

namespace comp::cli {

// The files of one frame (patterns expanded), as the command names them.
using FrameFiles = std::function<std::vector<std::string>(int frame)>;

// Which frames miss an input: `check` throws comp::Error for a file that cannot be read;
// every such file is said once on stderr ("comp: <path>: <why>"), all of them, not only
// the first. Returns the frames (in order) that miss at least one input.
std::vector<int> frames_missing_inputs(const std::vector<int>& frames, const FrameFiles& inputs,
                                       const std::function<void(const std::string&)>& check);

// Whether a frame's outputs are all there, complete and newer than every input: --resume
// skips such a frame. comp publishes a file only once it is complete (a temporary renamed
// at the end), so an output that exists is whole unless something else wrote it; an empty
// or non-regular file counts as missing. Newer: modified strictly later than every input
// (a file system with coarse times redoes a frame rather than keep a stale one).
bool outputs_up_to_date(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs);

// The paths of the script's live load() calls that have a frame pattern (#### or %04d),
// each once: without --frames such a load() reads frame 0, which the command hints at.
std::vector<std::string> load_frame_patterns(const expr::Script& script);

}  // namespace comp::cli

// comp (the command) — what was lost on the way, said once per output: NaN/Inf found in
// the inputs (counted on read), values an output format cannot hold (comp::WriteReport),
// and which part of a multi-part input was taken (-v). With --strict each loss is an error
// and the output is not written (docs/cli.md).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "comp/io.h"
#include "comp/stream.h"

namespace comp::cli {

// One input of a frame as the command read it: its script name, file and report.
struct ReadInput {
    std::string name, path;
    ReadReport report;
    const Image* image = nullptr;  // what the Graph reads it from (for pass_through_input)
};

// The lines for stderr about the inputs: NaN/Inf counts, and (verbose) the part taken of a
// multi-part file. Empty when there is nothing to say.
std::string input_notes(const std::vector<ReadInput>& inputs, bool verbose);

// With --strict: throws comp::IoError naming the first input that held NaN/Inf.
void refuse_nonfinite(const std::vector<ReadInput>& inputs);

// "comp: warning: PATH: ..." for what writing PATH lost; empty when nothing was.
std::string output_note(const std::string& path, const WriteReport& report);
// For -v: the Z and other channels an EXR output kept of the input its result passes
// through (docs/cli.md); empty when none.
std::string kept_note(const std::string& path, const WriteReport& report);

// A band sink that, before the wrapped one commits, asks `check` (which throws to refuse):
// --strict refuses an output whose streamed inputs held NaN/Inf, known only once every
// band was read.
std::unique_ptr<BandSink> checked_sink(std::unique_ptr<BandSink> sink, std::function<void()> check);

}  // namespace comp::cli

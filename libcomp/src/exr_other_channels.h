// comp — an EXR input's other channels (AOV layers), found on read and copied into an EXR
// output as it is written (internal to libcomp; comp/io.h's OtherChannels says what they
// are, docs/cli.md the rule). The pixels stay in the input file until the writer needs
// them: it reads the rows of each strip it writes, so a streamed output stays streamed.
#pragma once

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>

#include <memory>
#include <string>
#include <vector>

#include "comp/io.h"

namespace comp::exr {

// The channels of part `part` of the EXR at `path` besides those read as the image's
// colour, alpha and depth in `layer`, and besides the main layer's R, G, B, A, Y, Z (the
// output's own names). Subsampled channels (x or y sampling other than 1) are left out.
// Empty when the header cannot be read (the pixel path says why).
OtherChannels find_other_channels(const std::string& path, int part, const std::string& layer);

// Copies `channels` into an output being written to `target`.
class OtherChannelRows {
  public:
    // Opens the input part; throws IoError naming `target` when the input is missing or
    // has changed since it was read.
    OtherChannelRows(const OtherChannels& channels, const std::string& target);
    ~OtherChannelRows();
    // Adds the channels, each in its own pixel type, to the output's header.
    void add_to(Imf::Header& header) const;
    // Reads the channels' values for the output's rows `rows` (whole rows of its data
    // window), 0 where the input is not present, and inserts their slices into `fb`. The
    // buffers stay valid until the next call.
    void insert(Imf::FrameBuffer& fb, const Box& rows);

  private:
    struct State;
    std::unique_ptr<State> s_;
};

}  // namespace comp::exr

// comp — OpenEXR's C++ reader, for the EXR files OpenEXRCore cannot decode (internal).
//
// Debian 12's OpenEXRCore (3.1.5) has no DWAA/DWAB decoder, and reads B44 files with float
// channels wrong, while the C++ library of the same release decodes both; the fast path (exr_io.cpp) hands such files here and still
// reads them band by band, into the same slots, so which decoder ran is invisible.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "comp/image.h"

namespace comp::exr {

// True when this build's OpenEXRCore decodes `compression` (an exr_compression_t value)
// correctly for a part with (`wide_channels`) or without 32-bit channels.
bool core_decodes(int compression, bool wide_channels);

// Rows of one part, decoded by Imf::InputPart into an Image: channel `name` to float
// `slot` of each pixel (0..3: R, G, B, A) or to depth (slot 4). `data` is the data window
// OpenEXRCore read, which the bands are sized from. Throws IoError naming the file when
// OpenEXR cannot open or decode it, or reads the window or the channels differently.
class ImfRows {
  public:
    ImfRows(const std::string& path, int part, const Box& data, std::vector<std::pair<std::string, int>> slots);
    ~ImfRows();
    // Decodes the rows of band.data() (whole rows of the part's data window).
    void read_rows(Image& band);

  private:
    struct State;
    std::unique_ptr<State> s_;
};

}  // namespace comp::exr

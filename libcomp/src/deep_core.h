// comp — deep scanline EXRs read chunk by chunk with OpenEXRCore (deep_core.cpp), for
// DeepReader (deep_exr.cpp). OpenEXR's C++ deep API inflates each chunk's sample-count
// table twice more (readPixelSampleCounts for the band, then readPixels again), inflates
// with zlib's streaming inflate, and scatters every value through a per-pixel pointer;
// this reader inflates each table once (at open), inflates samples with libdeflate
// (exr_zip.h), copies each channel's run of a scanline's samples into the flat array in
// one strided loop, and works on a band's chunks on every core.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comp/deep.h"
#include "pages.h"

namespace comp::detail {

class CoreDeepReader {
  public:
    // A reader for `path`'s part 0 when it is a deep scanline part compressed with none,
    // ZIPS or ZIP and unsubsampled; null otherwise (RLE, tiles: the C++ API reads those).
    // `names[f]` is the file's channel for DeepSample field f (R, G, B, A, Z, ZBack; empty:
    // absent), `data` the part's data window.
    static std::unique_ptr<CoreDeepReader> open(const std::string& path, const Box& data,
                                                const std::array<std::string, 6>& names);
    ~CoreDeepReader();
    CoreDeepReader(const CoreDeepReader&) = delete;
    CoreDeepReader& operator=(const CoreDeepReader&) = delete;

    int lines_per_chunk() const;
    // Every pixel's sample count, row-major over the data window (counts.size() == area).
    void read_counts(PageVector<std::uint32_t>& counts);
    // The samples of d's rows (whole chunks of the data window, d's counts those
    // read_counts gave) into d's flat array; fields the file lacks are left as they are.
    void read_samples(DeepImage& d);

  private:
    struct State;
    explicit CoreDeepReader(std::unique_ptr<State> s);
    std::unique_ptr<State> s_;
};

}  // namespace comp::detail

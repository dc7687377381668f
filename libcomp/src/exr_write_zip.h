// comp — ZIP and ZIPS EXR output through OpenEXRCore's encode pipeline, its compress step
// replaced by libdeflate (exr_zip.h) and run on every core (internal to libcomp; exr_io.cpp's
// Writer uses it for those two compressions, Imf::OutputFile for the others).
//
// The header is OpenEXR's own: the Imf::Header the Writer builds (channels, windows,
// metadata, an input's other channels) is serialized by OpenEXR, read back by OpenEXRCore and
// copied into the output's part, so every attribute type OpenEXR knows is kept as it is.
// OpenEXRCore then writes the header, the offset table and the chunks.
#pragma once

#include <memory>

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>

#include "atomic_file.h"

namespace comp::exr {

class ZipChunkWriter {
  public:
    // `header`'s compression must be ZIP or ZIPS; `level` is libdeflate's (0-12). Throws
    // IoError naming file's target when OpenEXRCore refuses the header.
    ZipChunkWriter(detail::AtomicFile& file, const Imf::Header& header, int level);
    ~ZipChunkWriter();

    // As Imf::OutputFile::writePixels: rows [y0, y0 + rows) of the data window, the next
    // ones, from `fb` (a slice for every channel of the header, each in the channel's own
    // pixel type, addressed as OpenEXR addresses them: base + x * xStride + y * yStride).
    // Whole chunks are packed and deflated in parallel, written in order; the rows of a
    // chunk that is not complete yet are copied and kept until it is.
    void write_pixels(const Imf::FrameBuffer& fb, int y0, int rows);
    // Writes the offset table; throws IoError when rows are missing or a write failed.
    void finish();

  private:
    struct State;
    std::unique_ptr<State> s_;
};

}  // namespace comp::exr

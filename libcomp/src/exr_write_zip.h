// comp — ZIP and ZIPS EXR output through OpenEXRCore's encode pipeline, its compress step
// replaced by ISA-L's or libdeflate's deflate (exr_zip.h) in tasks on every core that overlap what the caller does
// next (internal to libcomp; exr_io.cpp's Writer uses it for those two compressions,
// Imf::OutputFile for the others).
//
// The header is OpenEXR's own: the Imf::Header the Writer builds (channels, windows,
// metadata, an input's other channels) is serialized by OpenEXR, read back by OpenEXRCore and
// copied into the output's part, so every attribute type OpenEXR knows is kept as it is.
// OpenEXRCore then writes the header, the offset table and the chunks.
#pragma once

#include <memory>
#include <optional>

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>

#include "atomic_file.h"

namespace comp::exr {

class ZipChunkWriter {
  public:
    // `header`'s compression must be ZIP or ZIPS; `level` is libdeflate's (0-12), none for
    // ISA-L's fast default (ZipDeflater). Throws IoError naming file's target when
    // OpenEXRCore refuses the header.
    ZipChunkWriter(detail::AtomicFile& file, const Imf::Header& header, std::optional<int> level);
    ~ZipChunkWriter();

    // As Imf::OutputFile::writePixels: rows [y0, y0 + rows) of the data window, the next
    // ones, from `fb` (a slice for every channel of the header, each in the channel's own
    // pixel type, addressed as OpenEXR addresses them: base + x * xStride + y * yStride).
    // Whole chunks are packed before this returns (fb may change after) and deflated by
    // tasks on the pool while the caller goes on; they are written, in order, by the next
    // call or finish(). The rows of a chunk that is not complete yet are copied and kept
    // until it is.
    void write_pixels(const Imf::FrameBuffer& fb, int y0, int rows);
    // Writes the last chunks and the offset table; throws IoError when rows are missing or a
    // write (or a deflate) failed.
    void finish();

  private:
    struct State;
    std::unique_ptr<State> s_;
};

}  // namespace comp::exr

// comp — OpenEXR's output stream into an AtomicFile (internal to libcomp), for every EXR
// writer: flat (exr_io.cpp) and deep (deep_exr.cpp). Its own header because it needs
// OpenEXR's headers, which exr_io.h's other users (the OpenImageIO module) do not have.
#pragma once

#include <ImfIO.h>

#include "atomic_file.h"

namespace comp::exr {

// OpenEXR's output stream, writing into an AtomicFile so that every byte is checked there
// (OpenEXR drops the errors of the last bytes it flushes while closing) and messages name
// the target, not the temporary. A failed write throws as OpenEXR's own file stream does.
// Every EXR writer (flat in exr_io.cpp, deep in deep_exr.cpp) writes through one.
class AtomicStream : public Imf::OStream {
  public:
    explicit AtomicStream(detail::AtomicFile& file);
    void write(const char c[], int n) override;
    uint64_t tellp() override;
    void seekp(uint64_t pos) override;

  private:
    detail::AtomicFile& file_;
};

}  // namespace comp::exr

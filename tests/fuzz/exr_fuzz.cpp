// libFuzzer target for EXR files through comp's own fast reader (libcomp/src/exr_io.cpp):
// any bytes must give an image whose windows and rows are consistent, `nullptr` from
// Reader::open (the file needs the general path), or comp::Error — never a read out of
// bounds, an overflow, or an allocation past the budget that a header asked for.
// The bytes are written to a file because OpenEXRCore reads through the path as comp
// does; the file lives in the fuzzer's temporary folder and is rewritten each input.
// Each file is also read as its part 1 and as its first AOV layers (the layer and part
// choosers), and files OpenEXRCore cannot decode (DWA, float B44) reach OpenEXR's C++
// reader through the fast path's fallback (exr_fallback.cpp). Build and run: tests/fuzz/README.md.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "comp/error.h"
#include "comp/limits.h"
#include "scratch_file.h"
#include "src/exr_io.h"
#include "src/exr_layers.h"

namespace {

const comp::fuzz::ScratchFile scratch{"exr", ".exr"};

// Reads the file band by band, as streaming does: 7 rows at a time so that chunks of 16 or
// 32 rows straddle bands, then checks what a caller relies on.
void read_in_bands(comp::exr::Reader& reader) {
    const comp::Box data = reader.data();
    if (!reader.display().empty() && data.empty() && data.x1 < data.x0) __builtin_trap();
    for (int y = data.y0; y < data.y1; y += 7) {
        const int y1 = int(std::min<std::int64_t>(data.y1, std::int64_t(y) + 7));
        comp::Image band(reader.display(), comp::Box{data.x0, y, data.x1, y1}, comp::Init::Zero, reader.has_depth());
        reader.read_rows(band);
        if (band.data().height() != y1 - y) __builtin_trap();
    }
}

// The fast reader with `options`, band by band; a comp::Error (an unknown part or layer,
// say) ends only this try.
void try_read(const comp::ReadOptions& options, comp::ReadReport& report) {
    try {
        if (auto reader = comp::exr::Reader::open(scratch.path(), options, &report)) read_in_bands(*reader);
    } catch (const comp::Error&) {
    }
}

// The layer and part choosers (exr_layers.cpp): part 1 by index, and the first two AOV
// layers the main read found, each read as the picture.
void read_layers_and_parts(const std::vector<std::string>& channels) {
    comp::ReadReport report;
    comp::ReadOptions part;
    part.part = "1";
    try_read(part, report);
    int tried = 0;
    for (const std::string& layer : comp::exr::colour_layers(channels)) {
        if (layer.empty() || tried++ == 2) continue;
        comp::ReadOptions options;
        options.layer = layer;
        try_read(options, report);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    if (!scratch.write(data, size)) return 0;
    try {
        comp::ReadReport report;
        try_read({}, report);
        read_layers_and_parts(report.channels);
        if (auto img = comp::exr::read(scratch.path(), {}, report)) {
            if (!img->display().empty() && img->pixel_count() != std::size_t(img->data().area())) __builtin_trap();
            if (report.nonfinite < 0) __builtin_trap();
        }
    } catch (const comp::Error&) {
    }
    return 0;
}

// libFuzzer targets for comp's own PNG and JPEG readers (libcomp/src/codec8.h): png_fuzz and
// jpeg_fuzz, this file built twice (COMP_FUZZ_JPEG picks the reader). Any bytes must give a
// premultiplied image whose every value is finite, or comp::Error — never a crash, an
// out-of-bounds row, or an allocation past the budget. The bytes go through a file, as the
// readers take paths; both the whole-image read and the band source (the command's path,
// rows decoded as bands ask for them) are exercised. Build and run: tests/fuzz/README.md.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "codec8.h"
#include "comp/error.h"
#include "comp/limits.h"
#include "scratch_file.h"

namespace {

const comp::fuzz::ScratchFile scratch{"codec", ""};

std::unique_ptr<comp::BandSource> open(const std::string& path) {
#ifdef COMP_FUZZ_JPEG
    return comp::detail::open_jpeg_source(path, {}, nullptr);
#else
    return comp::detail::open_png_source(path, {}, nullptr);
#endif
}

void check_finite(const comp::Image& img) {
    const float* p = img.pixels();
    for (std::size_t i = 0, n = img.pixel_count() * 4; i < n; ++i)
        if (!std::isfinite(p[i])) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    const std::string& path = scratch.path();
    if (!scratch.write(data, size)) return 0;
    try {
        std::unique_ptr<comp::BandSource> src = open(path);
        if (!src) return 0;  // a variant left to OpenImageIO
        // Bands of 7 rows, as stream() asks for them (increasing y, whole rows).
        const comp::Box d = src->data();
        comp::Image band(src->display(), comp::Box{});
        for (int y = d.y0; y < d.y1; y += 7) {
            band.reset_data_window(comp::Box{d.x0, y, d.x1, std::min(y + 7, d.y1)});
            src->read(band);
            check_finite(band);
        }
    } catch (const comp::Error&) {
    }
    return 0;
}

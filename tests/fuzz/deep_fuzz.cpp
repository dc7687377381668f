// libFuzzer target for deep EXR files through comp's deep reader (libcomp/src/deep_exr.cpp,
// comp/deep.h): any bytes must give bands whose windows and sample offsets are those asked
// for, or comp::Error — never a read out of bounds, an overflow, or an allocation past the
// budget that a header or a sample count asked for. Each band read is also flattened (the
// deep operations take whatever values the file holds: NaN depths, zback < z, alpha > 1).
// The file is also merged with itself band by band (comp::DeepBands). The bytes go through a
// file, as the reader takes a path. Build and run: tests/fuzz/README.md.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/limits.h"
#include "scratch_file.h"

namespace {

const comp::fuzz::ScratchFile scratch{"deep", ".exr"};

// Bands of 7 rows, as a streaming consumer reads them (tiles of 2 or 16 rows straddle them).
void read_in_bands(comp::DeepReader& reader) {
    const comp::Box data = reader.data();
    for (std::int64_t y = data.y0; y < data.y1; y += 7) {
        const int y1 = int(std::min<std::int64_t>(data.y1, y + 7));
        const comp::DeepImage band = reader.read_rows(int(y), y1);
        const comp::Box want{data.x0, int(y), data.x1, y1};
        if (!(band.data() == want) || std::int64_t(band.pixel_count()) != want.area()) __builtin_trap();
        if (band.offsets().back() != band.sample_count()) __builtin_trap();
        const comp::Image flat = comp::flatten(band);
        if (!(flat.data() == want)) __builtin_trap();
    }
}

// The file merged with itself a band of rows at a time (comp::DeepBands, what the command
// streams flatten(A over B) through): every band flattened into a reused buffer with Z.
void merge_in_bands(const std::string& path) {
    comp::DeepBands both = comp::DeepBands::merge(comp::DeepBands::file(path), comp::DeepBands::file(path));
    const comp::Box data = both.data();
    comp::Image band(both.display(), comp::Box{}, comp::Init::Uninitialized);
    for (std::int64_t y = data.y0; y < data.y1; y += 7) {
        band.reset_data_window(comp::Box{data.x0, int(y), data.x1, int(std::min<std::int64_t>(data.y1, y + 7))});
        band.add_depth();
        both.flatten(band);
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    if (!scratch.write(data, size)) return 0;
    try {
        (void)comp::is_deep_exr(scratch.path());  // the sniffing the CLI does first
        comp::DeepReader reader(scratch.path());
        read_in_bands(reader);
        merge_in_bands(scratch.path());
    } catch (const comp::Error&) {
    }
    return 0;
}

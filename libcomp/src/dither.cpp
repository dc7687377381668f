// comp — the ordered dither of 8-bit outputs (dither.h).
#include "dither.h"

#include <cmath>

namespace comp::detail {

float bayer_offset(int x, int y) {
    // The 4x4 Bayer (ordered-dither) index matrix: neighbouring thresholds are far apart, so
    // the pattern has no low-frequency structure.
    static const int bayer[4][4] = {{0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
    return (float(bayer[y & 3][x & 3]) + 0.5f) / 16.f - 0.5f;
}

void quantize_dithered(const float* values, std::size_t pixels, int channels, DitherOrigin at, std::uint8_t* out) {
    for (std::size_t i = 0; i < pixels; ++i) {
        const double offset = bayer_offset(at.x + int(i), at.y) + 0.5;
        for (int c = 0; c < channels; ++c) {
            const float v = values[i * std::size_t(channels) + std::size_t(c)];
            const double code = v > 0.f ? std::floor(double(v) * 255.0 + offset) : 0.0;  // NaN: 0
            *out++ = std::uint8_t(code > 255.0 ? 255.0 : code < 0.0 ? 0.0 : code);
        }
    }
}

}  // namespace comp::detail

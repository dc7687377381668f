// comp — GL_DITHER for 8-bit outputs (WriteOptions::dither): the one place the ordered
// dither's matrix and rounding live.
#pragma once

#include <cstddef>
#include <cstdint>

namespace comp::detail {

// Where a row of samples starts in the frame: the pattern follows the pixel's position.
struct DitherOrigin {
    int x = 0, y = 0;
};

// The ordered dither's offset at frame pixel (x, y), in codes: (b + 1/2)/16 - 1/2 for b the
// 4x4 Bayer matrix's entry at (x mod 4, y mod 4), so -15/32 .. +15/32, and zero on average
// over any 4x4 block (which is why a flat field keeps its mean).
float bayer_offset(int x, int y);

// Rounds `pixels` pixels of `channels` encoded values each (in [0, 1]; the pixels of one
// row from `at`) to 8 bits: floor(255 v + 1/2 + offset), clamped to 0..255, NaN to 0. Every
// channel is dithered with its pixel's offset, alpha included, as GL dithers each component.
void quantize_dithered(const float* values, std::size_t pixels, int channels, DitherOrigin at, std::uint8_t* out);

}  // namespace comp::detail

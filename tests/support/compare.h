// Comparing images in tests: bit for bit (with a message that names the first difference),
// float by float, and by the largest absolute error.
#pragma once

#include <gtest/gtest.h>

#include "comp/image.h"

namespace comp::test {

// The same display and data windows, depth channel or none, and the same bits in every
// float of every pixel and depth value (so +0 and -0 differ, and NaN equals only the same
// NaN). Use as EXPECT_TRUE(same_bits(a, b)); a failure says what differs first, e.g.
// "pixel (3, 1) channel A: 0.5 (0x3f000000) vs 0.25 (0x3e800000)".
::testing::AssertionResult same_bits(const Image& a, const Image& b);

// The same 32 bits.
bool same_bits(float a, float b);
// The same bits, or both NaN whatever their payloads: for results where any NaN is right.
bool same_or_both_nan(float a, float b);

// The largest |a - b| over every channel of every pixel of the display window (pixels
// outside a data window are 0); a NaN difference counts as infinity. The display windows
// must be equal: it fails the current test (EXPECT) when they are not, and measures over a's.
float max_abs_error(const Image& a, const Image& b);

}  // namespace comp::test

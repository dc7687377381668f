// Comparing images in tests (compare.h).
#include "support/compare.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

namespace comp::test {

namespace {

std::string bits_of(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    char text[64];
    std::snprintf(text, sizeof text, "%.9g (0x%08x)", double(v), unsigned(u));
    return text;
}

}  // namespace

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_or_both_nan(float a, float b) { return (std::isnan(a) && std::isnan(b)) || same_bits(a, b); }

::testing::AssertionResult same_bits(const Image& a, const Image& b) {
    if (!(a.display() == b.display()))
        return ::testing::AssertionFailure()
               << "display windows differ: " << to_string(a.display()) << " vs " << to_string(b.display());
    if (!(a.data() == b.data()))
        return ::testing::AssertionFailure()
               << "data windows differ: " << to_string(a.data()) << " vs " << to_string(b.data());
    if (a.has_depth() != b.has_depth())
        return ::testing::AssertionFailure() << "only " << (a.has_depth() ? "the first" : "the second")
                                             << " image has a depth channel";
    const Box& d = a.data();
    for (int y = d.y0; y < d.y1; ++y)
        for (int x = d.x0; x < d.x1; ++x) {
            const float *p = a.pixel(x, y), *q = b.pixel(x, y);
            for (int c = 0; c < Image::channels; ++c)
                if (!same_bits(p[c], q[c]))
                    return ::testing::AssertionFailure() << "pixel (" << x << ", " << y << ") channel " << "RGBA"[c]
                                                         << ": " << bits_of(p[c]) << " vs " << bits_of(q[c]);
            if (a.has_depth() && !same_bits(a.depth_row(y)[x - d.x0], b.depth_row(y)[x - d.x0]))
                return ::testing::AssertionFailure() << "pixel (" << x << ", " << y << ") depth: "
                                                     << bits_of(a.depth_row(y)[x - d.x0]) << " vs "
                                                     << bits_of(b.depth_row(y)[x - d.x0]);
        }
    return ::testing::AssertionSuccess();
}

float max_abs_error(const Image& a, const Image& b) {
    EXPECT_EQ(a.display(), b.display());
    float worst = 0;
    const Box& d = a.display();
    for (int y = d.y0; y < d.y1; ++y)
        for (int x = d.x0; x < d.x1; ++x) {
            const Pixel p = a.at(x, y), q = b.at(x, y);
            for (int c = 0; c < Image::channels; ++c) {
                const float e = std::fabs(p[std::size_t(c)] - q[std::size_t(c)]);
                if (!(e <= worst)) worst = std::isnan(e) ? INFINITY : e;
            }
        }
    return worst;
}

}  // namespace comp::test

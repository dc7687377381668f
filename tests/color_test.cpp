// Tests of the OpenColorIO wrapper (libcomp/src/color.h): names, aliases, roles, and that
// conversions touch colour only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "comp/error.h"
#include "src/color.h"  // private: unit tests of libcomp's OpenColorIO wrapper, which io.cpp uses

namespace {

double srgb_encode_continuous(double x) {
    // Inverse of OCIO's ExponentWithLinearTransform (gamma 2.4, offset 0.055).
    const double g = 2.4, o = 0.055, brk = o / (g - 1);
    const double at_brk = std::pow((brk + o) / (1 + o), g);
    return x <= at_brk ? x * (brk / at_brk) : (1 + o) * std::pow(x, 1 / g) - o;
}

TEST(Color, AliasesAndRolesResolveToConfigNames) {
    EXPECT_EQ(comp::color::canonical("srgb"), "sRGB");
    EXPECT_EQ(comp::color::canonical("sRGB - Texture"), "sRGB");
    EXPECT_EQ(comp::color::canonical("scene_linear"), "linear");
    EXPECT_EQ(comp::color::canonical("lin_rec709"), "linear");
    EXPECT_EQ(comp::color::canonical("data"), "raw");  // the data role
    EXPECT_THROW(comp::color::canonical(""), comp::Error);
}

TEST(Color, IdentityConversionsAreDetected) {
    EXPECT_TRUE(comp::color::is_identity("linear", "scene_linear"));
    EXPECT_TRUE(comp::color::is_identity("sRGB", "srgb"));
    EXPECT_FALSE(comp::color::is_identity("sRGB", "linear"));
}

TEST(Color, ConvertTouchesColourNeverAlpha) {
    // Alpha values that a colour transform would change if it were applied to them.
    std::vector<float> px = {0.5f, 0.25f, 1.f, 0.5f, 0.f, 0.04f, 2.f, -3.f, 0.2f, 0.2f, 0.2f, NAN};
    std::vector<float> original = px;
    comp::color::convert(px.data(), 3, "linear", "sRGB");
    EXPECT_EQ(px[3], 0.5f);
    EXPECT_EQ(px[7], -3.f);
    EXPECT_TRUE(std::isnan(px[11]));
    for (int i : {0, 1, 2, 4, 5, 8})
        EXPECT_NEAR(px[i], srgb_encode_continuous(original[i]), 2e-7) << i;
    EXPECT_GT(px[6], 1.f);  // above one stays above one: no clamp in the conversion
}

TEST(Color, LargeSpansGiveTheSameBitsAsSmallOnes) {
    // Large spans are split across threads; the result must not depend on the split.
    const std::size_t n = 100000;
    std::vector<float> big(n * 4), small(n * 4);
    for (std::size_t i = 0; i < big.size(); ++i) big[i] = small[i] = float(i % 1021) / 1020.f;
    comp::color::convert(big.data(), n, "sRGB", "linear");
    for (std::size_t i = 0; i < n; i += 1000) comp::color::convert(small.data() + i * 4, 1000, "sRGB", "linear");
    EXPECT_EQ(std::memcmp(big.data(), small.data(), big.size() * sizeof(float)), 0);
}

TEST(Color, EightBitCodesRoundTripExactly) {
    std::vector<float> px(256 * 4);
    for (int v = 0; v < 256; ++v) px[v * 4] = px[v * 4 + 1] = px[v * 4 + 2] = float(v) / 255.f;
    comp::color::convert(px.data(), 256, "sRGB", "linear");
    comp::color::convert(px.data(), 256, "linear", "sRGB");
    for (int v = 0; v < 256; ++v) EXPECT_EQ(std::floor(double(px[v * 4]) * 255 + 0.5), v);
}

}  // namespace

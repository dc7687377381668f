// GL_DITHER for 8-bit outputs (WriteOptions::dither, a scene's "dither"): off by default and
// then the bytes of today's encoder; on, every code within 1/2 + 15/32 of the exact value and
// a flat field's mean kept to 1/32 of a code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "comp/image.h"
#include "comp/io.h"
#include "src/dither.h"  // private: the matrix's offsets, checked against the definition
#include "support/files.h"

using comp::test::TempDir;

namespace {

constexpr double amplitude = 15.0 / 32.0;  // the largest Bayer offset, in codes

comp::Image flat(int w, int h, float v) {
    comp::Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.pixel(x, y);
            p[0] = p[1] = p[2] = v;
            p[3] = 1.f;
        }
    return img;
}

// The 8-bit codes of channel 0 of a PNG written in `colorspace`.
std::vector<int> codes(const comp::Image& img, const std::string& path, const std::string& colorspace, bool dither) {
    comp::WriteOptions wo;
    wo.data_type = "uint8";
    wo.colorspace = colorspace;
    wo.dither = dither;
    comp::write(img, path, wo);
    comp::ReadOptions ro;
    ro.colorspace = "raw";  // the stored codes, not decoded
    comp::Image back = comp::read(path, ro);
    std::vector<int> out;
    for (int y = 0; y < back.display().y1; ++y)
        for (int x = 0; x < back.display().x1; ++x) out.push_back(int(std::lround(back.at(x, y)[0] * 255.0)));
    return out;
}

double srgb_encode(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }

}  // namespace

TEST(Dither, BayerOffsetsAreSixteenDistinctValuesAveragingZero) {
    std::set<float> seen;
    double sum = 0;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
            const float d = comp::detail::bayer_offset(x, y);
            EXPECT_LE(std::abs(d), amplitude);
            EXPECT_EQ(d, comp::detail::bayer_offset(x + 4, y - 8));  // the pattern tiles the frame
            seen.insert(d);
            sum += d;
        }
    EXPECT_EQ(seen.size(), 16u);
    EXPECT_EQ(sum, 0.0);
}

TEST(Dither, OffByDefaultWritesTheSameBytes) {
    TempDir dir("comp-dither");
    comp::Image ramp(64, 8);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 64; ++x) {
            float* p = ramp.pixel(x, y);
            p[0] = p[1] = p[2] = float(x) / 64.f * 0.1f;
            p[3] = 1.f;
        }
    comp::WriteOptions plain;
    plain.data_type = "uint8";
    comp::write(ramp, dir.file("default.png"), plain);
    EXPECT_FALSE(comp::WriteOptions{}.dither);
    EXPECT_FALSE(comp::ReadReport{}.dither);
    comp::WriteOptions on = plain;
    on.dither = true;
    comp::write(ramp, dir.file("dithered.png"), on);
    EXPECT_NE(comp::test::slurp(dir.file("default.png")), comp::test::slurp(dir.file("dithered.png")));
    // 16-bit samples are never dithered.
    plain.data_type = on.data_type = "uint16";
    comp::write(ramp, dir.file("a16.png"), plain);
    comp::write(ramp, dir.file("b16.png"), on);
    EXPECT_EQ(comp::test::slurp(dir.file("a16.png")), comp::test::slurp(dir.file("b16.png")));
}

TEST(Dither, LinearFlatFieldsKeepTheirMeanWithinTheDitherAmplitude) {
    TempDir dir("comp-dither");
    for (float v : {0.2f, 0.30196f, 0.5f / 255.f, 100.3f / 255.f, 200.75f / 255.f, 0.999f}) {
        const std::vector<int> k = codes(flat(32, 16, v), dir.file("f.png"), "linear", true);
        double sum = 0;
        for (int c : k) {
            EXPECT_LE(std::abs(c - 255.0 * v), 0.5 + amplitude + 1e-6) << v;
            sum += c;
        }
        EXPECT_NEAR(sum / double(k.size()), 255.0 * v, 1.0 / 32 + 1e-6) << v;
        std::set<int> distinct(k.begin(), k.end());
        EXPECT_LE(distinct.size(), 2u) << v;  // neighbouring codes only
    }
}

TEST(Dither, SrgbFlatFieldsTooAndTheBlackAndWhiteEnds) {
    TempDir dir("comp-dither");
    for (float v : {0.0f, 0.05f, 0.18f, 0.6f, 1.0f}) {
        const double exact = 255.0 * srgb_encode(v);
        const std::vector<int> k = codes(flat(16, 16, v), dir.file("s.png"), "sRGB", true);
        double sum = 0;
        for (int c : k) {
            EXPECT_LE(std::abs(c - exact), 0.5 + amplitude + 1e-3) << v;
            sum += c;
        }
        EXPECT_NEAR(sum / double(k.size()), exact, 1.0 / 32 + 1e-3) << v;
        if (v == 0.f || v == 1.f) {
            EXPECT_EQ(std::set<int>(k.begin(), k.end()).size(), 1u);  // no noise on black or white
        }
    }
}

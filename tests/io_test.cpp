// Tests of the I/O edge: the alpha and colour policy (docs/numerical-policy.md), windows,
// channels, atomic writes, and the fast EXR path against OpenImageIO.
#include <gtest/gtest.h>

#include <ImfRgbaFile.h>
#include <libdeflate.h>
#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cfloat>
#include <csignal>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "comp/error.h"
#include "comp/image.h"
#include "comp/io.h"
#include "comp/stream.h"
#include "src/atomic_file.h"  // private: outputs are published whole or not at all
#include "src/exr_io.h"  // private: the fast EXR decoder (comp::exr::read) is checked on its own against OpenImageIO
#include "src/exr_zip.h"  // private: comp's ZIP inflate step, checked against OpenEXR's encoding of the chunk
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace fs = std::filesystem;
using comp::Box;
using comp::Image;
using comp::test::same_bits;
using comp::test::slurp;

namespace {

// A fresh folder per test, removed afterwards.
class IoTest : public ::testing::Test {
  protected:
    std::string file(const std::string& name) const { return folder.file(name); }
    const comp::test::TempDir folder{"comp-io-test"};
    const fs::path& dir = folder.path();
};

// IEC 61966-2-1 decode, in double.
double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
// The same curve as OpenColorIO's ExponentWithLinearTransform (gamma 2.4, offset 0.055)
// computes it: the linear toe is the tangent to the power segment, so it meets it at
// 0.055 / 1.4 with slope 12.9232 instead of IEC's 0.04045 and 12.92 (docs/numerical-policy.md).
double srgb_decode_continuous(double v) {
    const double g = 2.4, o = 0.055, brk = o / (g - 1);
    const double at_brk = std::pow((brk + o) / (1 + o), g);
    return v <= brk ? v * (at_brk / brk) : std::pow((v + o) / (1 + o), g);
}

// Writes raw values through OpenImageIO, with unassociated alpha left as given.
template <class T>
void write_raw(const std::string& path, int w, int h, int nch, OIIO::TypeDesc type, const std::vector<T>& v,
               const std::vector<std::string>& names = {}, bool unassociated = true) {
    OIIO::ImageSpec spec(w, h, nch, type);
    if (!names.empty()) {
        spec.channelnames = names;
        spec.alpha_channel = -1;
        for (int i = 0; i < nch; ++i)
            if (names[i] == "A") spec.alpha_channel = i;
    }
    if (unassociated) spec.attribute("oiio:UnassociatedAlpha", 1);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out) << OIIO::geterror();
    ASSERT_TRUE(out->open(path, spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(OIIO::BaseTypeFromC<T>::value, v.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

// Reads raw stored values through OpenImageIO, with unassociated alpha left as stored.
template <class T>
std::vector<T> read_raw(const std::string& path, OIIO::ImageSpec* spec_out = nullptr) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return {};
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<T> v(std::size_t(spec.width) * spec.height * spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::BaseTypeFromC<T>::value, v.data()));
    if (spec_out) *spec_out = spec;
    return v;
}

std::vector<std::string> leftovers(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().string());
    return out;
}

// --------------------------------------------------------------------------- PNG, sRGB

// 256 code values across x, one alpha per row (including 1/255 and 255/255).
const std::vector<int> alphas = {1, 2, 3, 5, 17, 64, 127, 128, 200, 254, 255};

std::vector<std::uint8_t> every_code_value_rgba() {
    std::vector<std::uint8_t> v;
    for (int a : alphas)
        for (int x = 0; x < 256; ++x) {
            v.push_back(std::uint8_t(x));
            v.push_back(std::uint8_t(255 - x));
            v.push_back(std::uint8_t((x * 7 + 3) % 256));
            v.push_back(std::uint8_t(a));
        }
    return v;
}

// Replacing a file starts the replacement's writeback as it is written (AtomicFile, every
// 8 MiB): the bytes published are every byte written, the seek back and rewrite included
// (an EXR's offset table), and a replacement abandoned half way leaves the old file as it was.
TEST_F(IoTest, AReplacementLargerThanTheWritebackStepIsPublishedWholeOrNotAtAll) {
    const std::string target = folder.file("big.bin");
    { std::ofstream(target, std::ios::binary) << "the old file"; }
    std::string bytes(std::size_t(21) << 20, '\0');  // crosses the step twice and ends between
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = char((i * 2654435761u) >> 24);
    {
        comp::detail::AtomicFile abandoned(target);
        ASSERT_TRUE(abandoned.write(bytes.data(), bytes.size()));
    }  // destroyed without a commit
    EXPECT_EQ(comp::test::slurp(target), "the old file");
    {
        comp::detail::AtomicFile f(target);
        for (std::size_t at = 0; at < bytes.size();) {  // uneven pieces, as an encoder writes
            const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1 + (at * 7919) % (3 << 20));
            ASSERT_TRUE(f.write(bytes.data() + at, n));
            at += n;
        }
        const std::string table(4096, 'T');  // rewritten after the rest, like an offset table
        ASSERT_TRUE(f.seek(1000));
        ASSERT_TRUE(f.write(table.data(), table.size()));
        bytes.replace(1000, table.size(), table);
        f.commit();
    }
    EXPECT_TRUE(comp::test::slurp(target) == bytes);
}

TEST_F(IoTest, PngReadIsSrgbDecodeTimesAlpha) {
    auto raw = every_code_value_rgba();
    write_raw(file("in.png"), 256, int(alphas.size()), 4, OIIO::TypeDesc::UINT8, raw);
    comp::ReadReport report;
    Image img = comp::read(file("in.png"), {}, report);
    EXPECT_TRUE(report.unassociated);
    EXPECT_EQ(report.colorspace, "sRGB");
    ASSERT_EQ(img.data(), (Box{0, 0, 256, int(alphas.size())}));
    for (int y = 0; y < int(alphas.size()); ++y)
        for (int x = 0; x < 256; ++x) {
            const std::uint8_t* s = &raw[(std::size_t(y) * 256 + x) * 4];
            const float* p = img.pixel(x, y);
            double a = s[3] / 255.0;
            EXPECT_FLOAT_EQ(p[3], float(a));
            for (int c = 0; c < 3; ++c) {
                double want = srgb_decode_continuous(s[c] / 255.0) * a;
                // float rounding of decode, pow and multiply: a few ulps.
                EXPECT_NEAR(p[c], want, 4e-7 * want + 1e-12) << "x=" << x << " alpha=" << s[3] << " c=" << c;
                // and IEC's piecewise curve: the same above code 10, within 0.03% in the toe.
                double iec = srgb_decode(s[c] / 255.0) * a;
                EXPECT_NEAR(p[c], iec, (s[c] > 10 ? 4e-7 : 3e-4) * iec + 1e-12) << "x=" << x << " c=" << c;
            }
        }
}

TEST_F(IoTest, PngRoundTripGivesSameBytesForEveryAlphaAboveZero) {
    auto raw = every_code_value_rgba();
    write_raw(file("in.png"), 256, int(alphas.size()), 4, OIIO::TypeDesc::UINT8, raw);
    Image img = comp::read(file("in.png"));
    comp::write(img, file("out.png"));
    OIIO::ImageSpec spec;
    auto back = read_raw<std::uint8_t>(file("out.png"), &spec);
    EXPECT_EQ(spec.nchannels, 4);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::UINT8);
    ASSERT_EQ(back.size(), raw.size());
    int mismatches = 0;
    for (std::size_t i = 0; i < raw.size(); ++i)
        if (back[i] != raw[i] && ++mismatches < 10)
            ADD_FAILURE() << "byte " << i << " (x=" << (i / 4) % 256 << ", alpha " << alphas[i / 4 / 256]
                          << "): " << int(raw[i]) << " came back as " << int(back[i]);
    EXPECT_EQ(mismatches, 0);
}

TEST_F(IoTest, Png16BitEveryCodeValueRoundTrips) {
    std::vector<std::uint16_t> raw(256 * 256 * 3);
    for (int i = 0; i < 65536; ++i) {
        raw[i * 3] = std::uint16_t(i);
        raw[i * 3 + 1] = std::uint16_t(65535 - i);
        raw[i * 3 + 2] = std::uint16_t((i * 7) & 0xffff);
    }
    write_raw(file("in16.png"), 256, 256, 3, OIIO::TypeDesc::UINT16, raw);
    Image img = comp::read(file("in16.png"));
    EXPECT_EQ(img.at(10, 10)[3], 1.f);
    comp::WriteOptions o;
    o.data_type = "uint16";
    comp::write(img, file("out16.png"), o);
    // comp writes alpha wherever the format has it: RGBA, alpha 65535.
    auto back = read_raw<std::uint16_t>(file("out16.png"));
    ASSERT_EQ(back.size(), raw.size() / 3 * 4);
    int mismatches = 0;
    for (std::size_t i = 0; i < 65536; ++i) {
        for (int c = 0; c < 3; ++c) mismatches += back[i * 4 + c] != raw[i * 3 + c];
        mismatches += back[i * 4 + 3] != 65535;
    }
    EXPECT_EQ(mismatches, 0);
}

TEST_F(IoTest, PngAlphaZeroStoresColourZero) {
    // An emissive pixel (colour at alpha 0) has no unassociated form; it is stored as 0.
    Image img(2, 1);
    img.set(0, 0, {0.5f, 0.25f, 1.f, 0.f});
    img.set(1, 0, {0.5f, 0.25f, 1.f, 1.f});
    comp::write(img, file("z.png"));
    auto back = read_raw<std::uint8_t>(file("z.png"));
    ASSERT_EQ(back.size(), 8u);
    EXPECT_EQ(back[0], 0);
    EXPECT_EQ(back[1], 0);
    EXPECT_EQ(back[2], 0);
    EXPECT_EQ(back[3], 0);
    EXPECT_EQ(back[4], 188);  // sRGB encode of 0.5 is 0.7354 -> 187.5 -> 188
    EXPECT_EQ(back[7], 255);
}

TEST_F(IoTest, AlphaAboveOneIsClampedKeepingTheColourOverBlack) {
    // From `plus`: (c, a) = (0.6, 2). Stored as alpha 1 with colour 0.6 (= c / min(a, 1)),
    // which is what the pixel looks like over black.
    Image img(1, 1);
    img.set(0, 0, {0.6f, 0.6f, 0.6f, 2.f});
    comp::write(img, file("plus.png"));
    auto back = read_raw<std::uint8_t>(file("plus.png"));
    ASSERT_EQ(back.size(), 4u);
    int want = int(std::floor(255 * (1.055 * std::pow(0.6, 1 / 2.4) - 0.055) + 0.5));
    EXPECT_EQ(back[0], want);
    EXPECT_EQ(back[3], 255);
    // EXR keeps it as it is.
    comp::WriteOptions f;
    f.data_type = "float";
    comp::write(img, file("plus.exr"), f);
    EXPECT_EQ(comp::read(file("plus.exr")).at(0, 0), (comp::Pixel{0.6f, 0.6f, 0.6f, 2.f}));
}

TEST_F(IoTest, RgbGreyAndGreyAlphaPng) {
    write_raw(file("rgb.png"), 2, 1, 3, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{255, 0, 128, 0, 64, 255});
    write_raw(file("y.png"), 2, 1, 1, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{128, 255});
    write_raw(file("ya.png"), 2, 1, 2, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{128, 51, 255, 0});
    const float h = float(srgb_decode(128 / 255.0));
    comp::ReadReport rep;
    Image rgb = comp::read(file("rgb.png"), {}, rep);
    EXPECT_FALSE(rep.had_alpha);
    EXPECT_NEAR(rgb.at(0, 0)[0], 1.f, 1e-7);
    EXPECT_EQ(rgb.at(0, 0)[1], 0.f);
    EXPECT_NEAR(rgb.at(0, 0)[2], h, 1e-6);
    EXPECT_EQ(rgb.at(0, 0)[3], 1.f);
    EXPECT_EQ(rgb.at(1, 0)[3], 1.f);

    Image y = comp::read(file("y.png"));
    comp::Pixel p = y.at(0, 0);
    EXPECT_NEAR(p[0], h, 1e-6);
    EXPECT_EQ(p[0], p[1]);
    EXPECT_EQ(p[0], p[2]);
    EXPECT_EQ(p[3], 1.f);

    Image ya = comp::read(file("ya.png"), {}, rep);
    EXPECT_TRUE(rep.had_alpha);
    EXPECT_TRUE(rep.unassociated);
    p = ya.at(0, 0);
    EXPECT_NEAR(p[3], 0.2f, 1e-7);
    EXPECT_NEAR(p[0], h * 0.2f, 1e-6);
    EXPECT_EQ(p[1], p[0]);
    EXPECT_EQ(ya.at(1, 0), (comp::Pixel{0.f, 0.f, 0.f, 0.f}));
}

TEST_F(IoTest, JpegHasNoAlphaAndStoresColourOverBlack) {
    const Image img = comp::test::solid_image(16, 16, {0.25f, 0.1f, 0.05f, 0.5f});  // premultiplied
    comp::write(img, file("a.jpg"));
    comp::ReadReport rep;
    Image back = comp::read(file("a.jpg"), {}, rep);
    EXPECT_FALSE(rep.had_alpha);
    comp::Pixel p = back.at(8, 8);
    EXPECT_EQ(p[3], 1.f);
    // The stored colour is the premultiplied one (the image over black), up to JPEG loss.
    EXPECT_NEAR(p[0], 0.25f, 0.02f);
    EXPECT_NEAR(p[1], 0.1f, 0.02f);
    EXPECT_NEAR(p[2], 0.05f, 0.02f);
}

TEST_F(IoTest, PngStoresTheDisplayWindow) {
    // PNG has no data window: the frame is written, zero outside the data window.
    Image img(Box{0, 0, 4, 3}, Box{1, 1, 6, 2});
    for (int x = 1; x < 6; ++x) img.set(x, 1, {1.f, 1.f, 1.f, 1.f});
    comp::write(img, file("w.png"));
    Image back = comp::read(file("w.png"));
    EXPECT_EQ(back.display(), (Box{0, 0, 4, 3}));
    EXPECT_EQ(back.data(), (Box{0, 0, 4, 3}));
    EXPECT_EQ(back.at(0, 1)[3], 0.f);
    EXPECT_EQ(back.at(1, 1), (comp::Pixel{1.f, 1.f, 1.f, 1.f}));
    EXPECT_EQ(back.at(3, 1), (comp::Pixel{1.f, 1.f, 1.f, 1.f}));
    EXPECT_EQ(back.at(1, 0)[3], 0.f);
}

TEST_F(IoTest, TiffIntegerIsUnassociatedAndFloatIsAssociated) {
    Image img(2, 1);
    img.set(0, 0, {0.1f, 0.2f, 0.3f, 0.5f});
    img.set(1, 0, {2.f, -1.f, 0.f, 1.f});
    comp::write(img, file("i.tif"));
    OIIO::ImageSpec spec;
    auto raw = read_raw<std::uint8_t>(file("i.tif"), &spec);
    EXPECT_EQ(spec.get_int_attribute("oiio:UnassociatedAlpha", 0), 1);
    ASSERT_EQ(raw.size(), 8u);
    EXPECT_EQ(raw[3], 128);  // 0.5 * 255 = 127.5 -> 128
    EXPECT_EQ(raw[4], 255);  // 2 clamped
    EXPECT_EQ(raw[5], 0);    // -1 clamped
    EXPECT_EQ(raw[0], 124);  // unpremultiplied 0.2, sRGB 0.48453 -> 123.56
    Image back = comp::read(file("i.tif"));
    EXPECT_NEAR(back.at(0, 0)[0], srgb_decode(124 / 255.0) * 128 / 255, 1e-6);

    comp::WriteOptions f;
    f.data_type = "float";
    comp::write(img, file("f.tif"), f);
    comp::ReadReport rep;
    Image fb = comp::read(file("f.tif"), {}, rep);
    EXPECT_FALSE(rep.unassociated);
    EXPECT_EQ(rep.colorspace, "linear");
    EXPECT_EQ(fb.at(0, 0), img.at(0, 0));
    EXPECT_EQ(fb.at(1, 0), img.at(1, 0));
}

// --------------------------------------------------------------------------- EXR

// Values that stress the policy: negative, above one, alpha above one, tiny, zero.
Image hdr_image(bool with_depth) {
    Image img(Box{0, 0, 7, 5}, Box{-2, 1, 6, 8}, comp::Init::Zero, with_depth);
    float vals[] = {-1.5f, 0.f, 0.25f, 1.f, 3.75f, 1000.f, -0.125f, 65504.f, 2.5f, 0.5f};
    int k = 0;
    for (int y = 1; y < 8; ++y)
        for (int x = -2; x < 6; ++x, ++k) {
            img.set(x, y, {vals[k % 10], vals[(k + 3) % 10], vals[(k + 7) % 10], vals[(k + 1) % 10]});
            if (with_depth) img.depth_row(y)[x + 2] = k == 5 ? std::numeric_limits<float>::infinity() : 0.5f * k;
        }
    return img;
}

TEST_F(IoTest, ExrFloatRoundTripIsExactWithWindowsAndDepth) {
    Image img = hdr_image(true);
    img.set(0, 2, {1e-40f, -3e38f, 1e30f, 0.7f});  // denormal, huge
    for (const char* compression : {"none", "zip", "piz", "zips", "rle"}) {
        comp::WriteOptions o;
        o.data_type = "float";
        o.compression = compression;
        comp::write(img, file("f.exr"), o);
        comp::ReadReport rep;
        Image back = comp::read(file("f.exr"), {}, rep);
        SCOPED_TRACE(compression);
        EXPECT_TRUE(same_bits(img, back));
        EXPECT_EQ(rep.nonfinite, 0);
    }
}

TEST_F(IoTest, ExrHalfRoundTripIsExactForHalfValuesAndRoundsToNearestEven) {
    Image img = hdr_image(true);
    comp::write(img, file("h.exr"));  // half is EXR's default
    EXPECT_TRUE(same_bits(img, comp::read(file("h.exr"))));

    // Values between halves: 1 + 2^-11 is a tie (-> 1, even), 1 + 3*2^-11 a tie (-> 1 + 2^-9),
    // 0.1 rounds to its nearest half. Depth stays float.
    Image odd(3, 1, comp::Init::Zero, true);
    odd.set(0, 0, {1.f + 0x1p-11f, 1.f + 3 * 0x1p-11f, 0.1f, 1.f / 3});
    odd.set(1, 0, {1e-8f, 70000.f, -2.0009765625f, 1.f});
    odd.depth_row(0)[0] = 0.1f;
    comp::write(odd, file("o.exr"));
    Image back = comp::read(file("o.exr"));
    EXPECT_EQ(back.at(0, 0)[0], 1.f);
    EXPECT_EQ(back.at(0, 0)[1], 1.f + 0x1p-9f);
    for (int x = 0; x < 2; ++x)
        for (int c = 0; c < 4; ++c)
            EXPECT_TRUE(same_bits(back.at(x, 0)[c], float(Imath::half(odd.at(x, 0)[c])))) << x << "," << c;
    EXPECT_TRUE(std::isinf(back.at(1, 0)[1]));  // 70000 is beyond half's range
    EXPECT_EQ(back.depth_row(0)[0], 0.1f);
}

TEST_F(IoTest, ExrNonFiniteValuesPropagateAndAreCounted) {
    Image img(3, 2);
    img.set(0, 0, {NAN, 1.f, INFINITY, 1.f});
    img.set(2, 1, {0.f, -INFINITY, 0.f, NAN});
    comp::WriteOptions o;
    o.data_type = "float";
    comp::write(img, file("nan.exr"), o);
    comp::ReadReport rep;
    Image back = comp::read(file("nan.exr"), {}, rep);
    EXPECT_EQ(rep.nonfinite, 4);
    EXPECT_TRUE(std::isnan(back.at(0, 0)[0]));
    EXPECT_EQ(back.at(0, 0)[2], INFINITY);
    EXPECT_EQ(back.at(2, 1)[1], -INFINITY);
    // Float RGBA lines of 4 pixels and more are interleaved (and counted) four pixels at a time,
    // uncompressed and ZIP alike: values in every lane and in the tail are counted once each.
    Image wide(9, 3);
    wide.set(0, 0, {NAN, 0.f, 0.f, 1.f});
    wide.set(3, 0, {0.f, 0.f, 0.f, INFINITY});
    wide.set(5, 1, {0.f, -INFINITY, NAN, 1.f});
    wide.set(8, 2, {0.f, 0.f, 0.f, NAN});  // the tail
    for (const char* compression : {"none", "zip"}) {
        o.compression = compression;
        comp::write(wide, file("wide.exr"), o);
        Image again = comp::read(file("wide.exr"), {}, rep);
        EXPECT_EQ(rep.nonfinite, 5) << compression;
        EXPECT_TRUE(std::isnan(again.at(5, 1)[2])) << compression;
        EXPECT_EQ(again.at(3, 0)[3], INFINITY) << compression;
    }
    // The general path counts the same way.
    comp::write(img, file("nan.tif"), o);
    comp::read(file("nan.tif"), {}, rep);
    EXPECT_EQ(rep.nonfinite, 4);
}

TEST_F(IoTest, ExrRgbOnlyAndGreyGetAlphaOne) {
    write_raw(file("rgb.exr"), 2, 1, 3, OIIO::TypeDesc::FLOAT, std::vector<float>{2.f, -1.f, 0.5f, 0.f, 0.f, 7.f},
              {"R", "G", "B"}, false);
    write_raw(file("y.exr"), 2, 1, 1, OIIO::TypeDesc::FLOAT, std::vector<float>{0.25f, 4.f}, {"Y"}, false);
    EXPECT_EQ(comp::read(file("rgb.exr")).at(0, 0), (comp::Pixel{2.f, -1.f, 0.5f, 1.f}));
    EXPECT_EQ(comp::read(file("rgb.exr")).at(1, 0), (comp::Pixel{0.f, 0.f, 7.f, 1.f}));
    EXPECT_EQ(comp::read(file("y.exr")).at(1, 0), (comp::Pixel{4.f, 4.f, 4.f, 1.f}));
}

TEST_F(IoTest, MoreThanFourChannelsByNameOrAnErrorListingThem) {
    // Channels stored sorted: A, B, G, R, mask, ... ; picked by name.
    write_raw(file("aov.exr"), 1, 1, 6, OIIO::TypeDesc::FLOAT, std::vector<float>{0.1f, 0.2f, 0.3f, 0.5f, 9.f, 8.f},
              {"R", "G", "B", "A", "mask", "Z"}, false);
    Image img = comp::read(file("aov.exr"));
    EXPECT_EQ(img.at(0, 0), (comp::Pixel{0.1f, 0.2f, 0.3f, 0.5f}));
    ASSERT_TRUE(img.has_depth());
    EXPECT_EQ(img.depth_at(0, 0), 8.f);

    // Y with "alpha" spelled out, plus extras, through a TIFF (the general path).
    write_raw(file("ya.exr"), 1, 1, 5, OIIO::TypeDesc::FLOAT, std::vector<float>{0.5f, 0.25f, 1.f, 2.f, 3.f},
              {"Y", "alpha", "u", "v", "w"}, false);
    EXPECT_EQ(comp::read(file("ya.exr")).at(0, 0), (comp::Pixel{0.5f, 0.5f, 0.5f, 0.25f}));

    write_raw(file("uv.exr"), 1, 1, 5, OIIO::TypeDesc::FLOAT, std::vector<float>{1, 2, 3, 4, 5},
              {"u", "v", "w", "x", "q"}, false);
    try {
        comp::read(file("uv.exr"));
        FAIL() << "expected an error";
    } catch (const comp::IoError& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("uv.exr"), std::string::npos) << m;
        for (const char* n : {"u", "v", "w", "x", "q"}) EXPECT_NE(m.find(n), std::string::npos) << m;
        EXPECT_NE(m.find("5 channels"), std::string::npos) << m;
    }
}

TEST_F(IoTest, LuminanceChromaExrIsAnErrorNotGrey) {
    // Y with subsampled RY/BY: neither path may read it as grey, dropping the chroma.
    std::vector<Imf::Rgba> px(64, Imf::Rgba(0.8f, 0.2f, 0.1f, 1.f));
    {
        Imf::RgbaOutputFile f(file("yc.exr").c_str(), 8, 8, Imf::WRITE_YCA);
        f.setFrameBuffer(px.data(), 1, 8);
        f.writePixels(8);
    }
    comp::ReadReport rep;
    EXPECT_FALSE(comp::exr::read(file("yc.exr"), {}, rep).has_value());
    EXPECT_THROW(comp::read(file("yc.exr")), comp::IoError);
}

// The fast reader against OpenImageIO's, bit for bit, over the layouts files come in.
TEST_F(IoTest, FastExrReaderEqualsOpenImageIO) {
    const int w = 37, h = 29;  // not a multiple of tiles or of 16-line zip chunks
    for (OIIO::TypeDesc type : {OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::HALF})
        for (bool tiled : {false, true})
            for (const char* compression : {"none", "zip", "piz"})
                for (int layout = 0; layout < 3; ++layout) {  // RGBAZ, RGB, RGBA
                    const bool with_alpha = layout != 1, with_z = layout == 0;
                    const int nch = layout == 0 ? 5 : layout == 1 ? 3 : 4;
                    OIIO::ImageSpec spec(w, h, nch, type);
                    spec.x = -3;
                    spec.y = 4;
                    spec.full_x = 0;
                    spec.full_y = 0;
                    spec.full_width = 30;
                    spec.full_height = 30;
                    if (with_z) {
                        spec.channelnames = {"R", "G", "B", "A", "Z"};
                        spec.alpha_channel = 3;
                        spec.z_channel = 4;
                        spec.channelformats = {type, type, type, type, OIIO::TypeDesc::FLOAT};
                    }
                    if (tiled) spec.tile_width = spec.tile_height = 16;
                    spec.attribute("compression", compression);
                    std::vector<float> v(std::size_t(w) * h * nch);
                    for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(float(i) * 0.37f) * 4.f - 1.f;
                    v[7] = NAN;
                    std::string path = file("fast.exr");
                    auto out = OIIO::ImageOutput::create(path);
                    ASSERT_TRUE(out->open(path, spec)) << out->geterror();
                    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, v.data()));
                    ASSERT_TRUE(out->close());

                    SCOPED_TRACE(std::string(type.c_str()) + (tiled ? " tiled " : " scanline ") + compression +
                                 std::to_string(nch) + " channels");
                    comp::ReadReport rep;
                    std::optional<Image> fast = comp::exr::read(path, {}, rep);
                    ASSERT_TRUE(fast.has_value());
                    EXPECT_EQ(fast->data(), (Box{-3, 4, -3 + w, 4 + h}));
                    EXPECT_EQ(fast->display(), (Box{0, 0, 30, 30}));
                    EXPECT_EQ(rep.nonfinite, 1);
                    auto ref = read_raw<float>(path);
                    ASSERT_EQ(ref.size(), v.size());
                    for (int y = 0; y < h; ++y)
                        for (int x = 0; x < w; ++x) {
                            const float* r = &ref[(std::size_t(y) * w + x) * nch];
                            const float* p = fast->pixel(x - 3, y + 4);
                            for (int c = 0; c < 3; ++c) ASSERT_TRUE(same_bits(p[c], r[c])) << x << "," << y << "," << c;
                            ASSERT_TRUE(same_bits(p[3], with_alpha ? r[3] : 1.f));
                            if (with_z) {
                                ASSERT_TRUE(same_bits(fast->depth_row(y + 4)[x], r[4]));
                            }
                        }
                }
}

// Noise does not deflate, so its ZIP chunks are stored raw (packed size = unpacked size):
// read through the thread's packed buffer (exr_zip.cpp's read step) and unpacked by
// OpenEXRCore from there, beside compressible chunks of the same file.
TEST_F(IoTest, ZipChunksStoredRawReadBackExactly) {
    Image img(Box{0, 0, 19, 40}, Box{0, 0, 19, 40}, comp::Init::Zero);
    std::uint32_t seed = 3;
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 19; ++x) {
            auto noise = [&] {  // uniform bits, redrawn when not finite
                float f;
                do {
                    seed = seed * 1664525u + 1013904223u;
                    const std::uint32_t bits = seed ^ (seed >> 15) * 2654435761u;
                    std::memcpy(&f, &bits, 4);
                } while (!std::isfinite(f));
                return f;
            };
            if (y < 16) {
                img.set(x, y, {noise(), noise(), noise(), noise()});
            } else {
                img.set(x, y, {0.25f, 0.5f, float(x), 1.f});  // later chunks compress
            }
        }
    for (const char* compression : {"zip", "zips"}) {
        comp::WriteOptions o;
        o.data_type = "float";
        o.compression = compression;
        comp::write(img, file("raw.exr"), o);
        SCOPED_TRACE(compression);
        EXPECT_GT(fs::file_size(file("raw.exr")), 16u * 19 * 16);  // the first 16 rows are stored raw
        EXPECT_TRUE(same_bits(img, comp::read(file("raw.exr"))));
    }
}

// ZIP and ZIPS chunks whose lines hold a channel comp skips (C, sorted between B and G, in
// half beside float colour) or a grey channel alone: the ZIP step (exr_zip.cpp) sums through
// the skipped bytes and copies each wanted channel to its place, as OpenEXRCore would.
TEST_F(IoTest, FastExrReaderSkipsUnwantedChannelsOfZipChunks) {
    const int w = 37, h = 29;
    for (const char* compression : {"zip", "zips"})
        for (bool grey : {false, true}) {
            const OIIO::TypeDesc type = grey ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
            const int nch = grey ? 1 : 5;
            OIIO::ImageSpec spec(w, h, nch, type);
            if (grey) {
                spec.channelnames = {"Y"};
            } else {
                spec.channelnames = {"R", "G", "B", "A", "C"};
                spec.alpha_channel = 3;
                spec.channelformats = {type, type, type, type, OIIO::TypeDesc::HALF};
            }
            spec.attribute("compression", compression);
            std::vector<float> v(std::size_t(w) * h * nch);
            for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(float(i) * 0.29f) * 3.f;
            const std::string path = file("skip.exr");
            auto out = OIIO::ImageOutput::create(path);
            ASSERT_TRUE(out->open(path, spec)) << out->geterror();
            ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, v.data()));
            ASSERT_TRUE(out->close());
            SCOPED_TRACE(std::string(compression) + (grey ? " grey" : " RGBA + C"));
            comp::ReadReport rep;
            std::optional<Image> fast = comp::exr::read(path, {}, rep);
            ASSERT_TRUE(fast.has_value());
            auto ref = read_raw<float>(path);
            ASSERT_EQ(ref.size(), v.size());
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const float* r = &ref[(std::size_t(y) * w + x) * nch];
                    const float* p = fast->pixel(x, y);
                    for (int c = 0; c < 3; ++c) ASSERT_TRUE(same_bits(p[c], r[grey ? 0 : c])) << x << "," << y << "," << c;
                    ASSERT_TRUE(same_bits(p[3], grey ? 1.f : r[3])) << x << "," << y;
                }
        }
}

TEST_F(IoTest, ExrCompressionChoiceIsHonoured) {
    Image img = hdr_image(false);
    for (const char* c : {"none", "zip", "piz", "pxr24", "b44", "dwaa"}) {
        comp::WriteOptions o;
        o.compression = c;
        comp::write(img, file("c.exr"), o);
        auto in = OIIO::ImageInput::open(file("c.exr"));
        ASSERT_TRUE(in);
        EXPECT_EQ(in->spec().get_string_attribute("compression"), c);
    }
    comp::WriteOptions bad;
    bad.compression = "lzw9";
    try {
        comp::write(img, file("c.exr"), bad);
        FAIL();
    } catch (const comp::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("piz"), std::string::npos) << e.what();
    }
}

// --------------------------------------------------------------------------- bands

TEST_F(IoTest, ExrBandSourceServesTheSamePixelsAsAWholeRead) {
    const int w = 23, h = 61;
    for (bool tiled : {false, true})
        for (OIIO::TypeDesc type : {OIIO::TypeDesc::FLOAT, OIIO::TypeDesc::HALF}) {
            OIIO::ImageSpec spec(w, h, 4, type);
            spec.x = 2;
            spec.y = 3;  // chunks start at row 3; bands below start elsewhere and straddle them
            spec.full_width = 30;
            spec.full_height = 70;
            if (tiled) spec.tile_width = spec.tile_height = 16;
            spec.attribute("compression", "zip");
            std::vector<float> v(std::size_t(w) * h * 4);
            for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::cos(float(i) * 0.11f) * 3.f;
            auto out = OIIO::ImageOutput::create(file("b.exr"));
            ASSERT_TRUE(out->open(file("b.exr"), spec));
            ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, v.data()));
            ASSERT_TRUE(out->close());
            SCOPED_TRACE(std::string(type.c_str()) + (tiled ? " tiled" : " scanline"));

            Image whole = comp::read(file("b.exr"));
            auto source = comp::open_exr_band_source(file("b.exr"));
            ASSERT_TRUE(source);
            EXPECT_EQ(source->data(), whole.data());
            EXPECT_EQ(source->display(), whole.display());
            for (int y0 = 3; y0 < 3 + h; y0 += 7) {  // 7-row bands: most straddle a chunk
                Box rows{2, y0, 2 + w, std::min(y0 + 7, 3 + h)};
                Image band(whole.display(), rows, comp::Init::Uninitialized);
                source->read(band);
                for (int y = rows.y0; y < rows.y1; ++y)
                    ASSERT_EQ(std::memcmp(band.row(y), whole.row(y), std::size_t(w) * 16), 0) << "row " << y;
            }
        }
}

// The fast reader reads through a 512 KiB window per thread (exr_io.cpp, ReadWindow): chunks
// that cross the window's end, a chunk larger than the window (read without it), and two
// files read band by band in turn on one thread (one window serving both, refilled for each)
// must give the pixels as written, bit for bit, uncompressed and ZIP alike; a file cut short
// is an error naming it, whichever of its chunks the window held.
TEST_F(IoTest, ExrReadWindowServesEveryChunkAsWritten) {
    auto pattern = [](int w, int h, float phase) {
        Image img(w, h, comp::Init::Uninitialized);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float v = std::sin(float(x) * 0.013f + float(y) * 0.29f + phase);
                img.set(x, y, {v, v * 0.5f, -v, 0.25f + 0.5f * std::fabs(v)});
            }
        return img;
    };
    // 3001 px: a 48,016-byte line, so lines straddle every window edge; 140,001 px: a 2.24 MB
    // line, larger than the window.
    for (const int w : {3001, 140001})
        for (const char* compression : {"none", "zip"}) {
            SCOPED_TRACE(std::to_string(w) + " wide, " + compression);
            const int h = w > 10000 ? 3 : 97;
            const Image a = pattern(w, h, 0.f), b = pattern(w, h, 1.f);
            comp::WriteOptions o;
            o.data_type = "float";
            o.compression = compression;
            comp::write(a, file("a.exr"), o);
            comp::write(b, file("b.exr"), o);
            EXPECT_TRUE(same_bits(comp::read(file("a.exr")), a));
            auto sa = comp::open_exr_band_source(file("a.exr")), sb = comp::open_exr_band_source(file("b.exr"));
            ASSERT_TRUE(sa && sb);
            for (int y0 = 0; y0 < h; y0 += 5)
                for (const auto& [source, want] : {std::pair{sa.get(), &a}, std::pair{sb.get(), &b}}) {
                    const Box rows{0, y0, w, std::min(y0 + 5, h)};
                    Image band(want->display(), rows, comp::Init::Uninitialized);
                    source->read(band);
                    for (int y = rows.y0; y < rows.y1; ++y)
                        ASSERT_EQ(std::memcmp(band.row(y), want->row(y), std::size_t(w) * 16), 0) << "row " << y;
                }
            // Cut in the middle of the last chunk: an error naming the file, not a crash.
            const std::string bytes = slurp(file("a.exr"));
            comp::test::write_text(file("cut.exr"), bytes.substr(0, bytes.size() - 100));
            try {
                comp::read(file("cut.exr"));
                ADD_FAILURE() << "a file cut short was read";
            } catch (const comp::Error& e) {
                EXPECT_NE(std::string(e.what()).find(file("cut.exr")), std::string::npos) << e.what();
            }
        }
}

TEST_F(IoTest, ExrBandSourceAndSinkDeclineWhatTheyCannotDo) {
    write_raw(file("p.png"), 1, 1, 3, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{1, 2, 3});
    EXPECT_FALSE(comp::open_exr_band_source(file("p.png")));
    comp::write(Image(2, 2), file("s.exr"));
    comp::ReadOptions srgb;
    srgb.colorspace = "sRGB";
    EXPECT_FALSE(comp::open_exr_band_source(file("s.exr"), srgb));
    EXPECT_FALSE(comp::open_exr_band_sink(file("x.png"), Box{0, 0, 2, 2}, Box{0, 0, 2, 2}));
    comp::WriteOptions bad;
    bad.compression = "lzw";
    EXPECT_THROW(comp::open_exr_band_sink(file("x.exr"), Box{0, 0, 2, 2}, Box{0, 0, 2, 2}, bad), comp::IoError);
    EXPECT_EQ(leftovers(dir), std::vector<std::string>{});
}

TEST_F(IoTest, ExrBandSinkWritesWhatWriteWritesAndOnlyOnCommit) {
    Image img = hdr_image(false);
    for (const char* data_type : {"half", "float"}) {
        comp::WriteOptions o;
        o.data_type = data_type;
        o.compression = "piz";
        comp::write(img, file("whole.exr"), o);
        std::ofstream(file("banded.exr")) << "old";
        {
            // Abandoned half way: the old file stays, no temporary is left.
            auto sink = comp::open_exr_band_sink(file("banded.exr"), img.display(), img.data(), o);
            ASSERT_TRUE(sink);
            Image band(img.display(), Box{img.data().x0, img.data().y0, img.data().x1, img.data().y0 + 3});
            sink->write(band);
        }
        EXPECT_EQ(slurp(file("banded.exr")), "old");
        EXPECT_EQ(leftovers(dir), std::vector<std::string>{});

        auto sink = comp::open_exr_band_sink(file("banded.exr"), img.display(), img.data(), o);
        for (int y0 = img.data().y0; y0 < img.data().y1; y0 += 3) {
            Box rows{img.data().x0, y0, img.data().x1, std::min(y0 + 3, img.data().y1)};
            Image band(img.display(), rows);
            for (int y = rows.y0; y < rows.y1; ++y) std::memcpy(band.row(y), img.row(y), std::size_t(rows.width()) * 16);
            sink->write(band);
        }
        sink->commit();
        SCOPED_TRACE(data_type);
        EXPECT_TRUE(same_bits(comp::read(file("whole.exr")), comp::read(file("banded.exr"))));
        EXPECT_EQ(leftovers(dir), std::vector<std::string>{});
    }
}

// --------------------------------------------------------------------------- colour

TEST_F(IoTest, ColourSpacesOfTheBuiltInConfig) {
    auto names = comp::colorspaces();
    for (const char* n : {"linear", "sRGB", "raw"})
        EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

TEST_F(IoTest, UnknownColourSpaceListsTheKnownOnes) {
    write_raw(file("p.png"), 1, 1, 3, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{1, 2, 3});
    comp::ReadOptions o;
    o.colorspace = "rec2020-ish";
    try {
        comp::read(file("p.png"), o);
        FAIL();
    } catch (const comp::IoError& e) {
        std::string m = e.what();
        for (const char* n : {"rec2020-ish", "linear", "sRGB", "raw", "p.png"})
            EXPECT_NE(m.find(n), std::string::npos) << m;
    }
    comp::WriteOptions w;
    w.colorspace = "nope";
    EXPECT_THROW(comp::write(Image(1, 1), file("q.png"), w), comp::IoError);
    EXPECT_FALSE(fs::exists(file("q.png")));
}

TEST_F(IoTest, ColourSpaceOverrides) {
    // raw: an 8-bit PNG read as data is v/255, no decode.
    write_raw(file("p.png"), 1, 1, 3, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{128, 0, 255});
    comp::ReadOptions raw;
    raw.colorspace = "raw";
    EXPECT_FLOAT_EQ(comp::read(file("p.png"), raw).at(0, 0)[0], 128 / 255.f);
    // An EXR declared sRGB is decoded (colour only).
    Image img(1, 1);
    img.set(0, 0, {0.5f, 1.f, 0.f, 1.f});
    comp::write(img, file("s.exr"));
    comp::ReadOptions srgb;
    srgb.colorspace = "sRGB";
    comp::Pixel p = comp::read(file("s.exr"), srgb).at(0, 0);
    EXPECT_NEAR(p[0], srgb_decode(0.5), 1e-6);
    EXPECT_NEAR(p[1], 1.f, 1e-6);
    EXPECT_EQ(p[3], 1.f);
    // Writing a PNG as raw stores linear values quantized: 0.5 -> 128.
    comp::WriteOptions w;
    w.colorspace = "raw";
    comp::write(img, file("r.png"), w);
    EXPECT_EQ(read_raw<std::uint8_t>(file("r.png"))[0], 128);
}

TEST_F(IoTest, OcioEnvironmentVariableIsHonoured) {
    // A config whose "sRGB" is a plain 2.0 gamma and whose linear space has another name.
    const char* config = R"(ocio_profile_version: 2
roles:
  default: lin
  scene_linear: lin
  data: numbers
file_rules:
  - !<Rule> {name: Default, colorspace: default}
displays:
  d:
    - !<View> {name: v, colorspace: lin}
colorspaces:
  - !<ColorSpace>
    name: lin
  - !<ColorSpace>
    name: numbers
    isdata: true
  - !<ColorSpace>
    name: sRGB
    to_scene_reference: !<ExponentTransform> {value: 2.0}
)";
    std::ofstream(file("test.ocio")) << config;
    write_raw(file("p.png"), 1, 1, 3, OIIO::TypeDesc::UINT8, std::vector<std::uint8_t>{128, 255, 0});
    // Puts $OCIO back however the test ends.
    struct Restore {
        std::string saved;
        bool had;
        Restore() : had(std::getenv("OCIO")) { saved = had ? std::getenv("OCIO") : ""; }
        ~Restore() { had ? setenv("OCIO", saved.c_str(), 1) : unsetenv("OCIO"); }
        void now() const { had ? setenv("OCIO", saved.c_str(), 1) : unsetenv("OCIO"); }
    } restore;
    setenv("OCIO", file("test.ocio").c_str(), 1);
    std::vector<std::string> names;
    float v = 0;
    std::string error;
    try {
        names = comp::colorspaces();
        v = comp::read(file("p.png")).at(0, 0)[0];
    } catch (const std::exception& e) {
        error = e.what();
    }
    restore.now();
    EXPECT_EQ(error, "");
    EXPECT_EQ(names, (std::vector<std::string>{"lin", "numbers", "sRGB"}));
    EXPECT_NEAR(v, std::pow(128 / 255.0, 2.0), 1e-6);
    // Back to the built-in config.
    EXPECT_NEAR(comp::read(file("p.png")).at(0, 0)[0], srgb_decode(128 / 255.0), 1e-6);

    setenv("OCIO", file("missing.ocio").c_str(), 1);
    EXPECT_THROW(comp::colorspaces(), comp::Error);
}

// --------------------------------------------------------------------------- policy

TEST(Unpremultiply, NeverMakesNanOrInfFromFiniteValues) {
    const float denormal = std::numeric_limits<float>::denorm_min();
    std::vector<float> px = {
        0.5f,  0.25f, 1.f,   0.f,       // alpha 0: colour 0
        0.5e-30f, 1e-30f, 0.f, 1e-30f,  // tiny alpha: exact quotient
        1.f,   -1.f,  0.f,   denormal,  // denormal alpha: quotient overflows -> +-FLT_MAX
        0.3f,  0.3f,  0.3f,  -0.5f,     // negative alpha: colour 0
        0.3f,  0.3f,  0.3f,  NAN,       // NaN alpha: colour 0
        0.6f,  1.2f,  0.f,   2.f,       // alpha > 1
    };
    std::vector<float> clamped = px;
    comp::unpremultiply(px.data(), 6, false);
    comp::unpremultiply(clamped.data(), 6, true);
    for (std::size_t i = 0; i < px.size(); ++i)
        if (i % 4 != 3) {
            EXPECT_TRUE(std::isfinite(px[i])) << i;
            EXPECT_TRUE(std::isfinite(clamped[i])) << i;
        }
    EXPECT_EQ(px[0], 0.f);
    EXPECT_EQ(px[2], 0.f);
    EXPECT_EQ(px[3], 0.f);  // alpha untouched
    EXPECT_FLOAT_EQ(px[4], 0.5f);
    EXPECT_FLOAT_EQ(px[5], 1.f);
    EXPECT_EQ(px[8], FLT_MAX);
    EXPECT_EQ(px[9], -FLT_MAX);
    EXPECT_EQ(px[10], 0.f);
    EXPECT_EQ(px[12], 0.f);
    EXPECT_EQ(px[16], 0.f);
    EXPECT_FLOAT_EQ(px[20], 0.3f);     // 0.6 / 2
    EXPECT_FLOAT_EQ(clamped[20], 0.6f);  // 0.6 / min(2, 1)
    EXPECT_FLOAT_EQ(clamped[21], 1.2f);
    EXPECT_EQ(clamped[23], 2.f);
}

TEST_F(IoTest, WritingTinyAlphaGivesFiniteClampedBytes) {
    Image img(3, 1);
    img.set(0, 0, {1.f, 0.5f, 0.f, std::numeric_limits<float>::denorm_min()});
    img.set(1, 0, {1e-30f, 0.f, 0.f, 1e-30f});
    img.set(2, 0, {NAN, INFINITY, -INFINITY, 1.f});
    comp::write(img, file("t.png"));
    auto b = read_raw<std::uint8_t>(file("t.png"));
    ASSERT_EQ(b.size(), 12u);
    EXPECT_EQ(b[0], 255);  // huge colour clamps at 1
    EXPECT_EQ(b[3], 0);    // alpha rounds to 0
    EXPECT_EQ(b[4], 255);  // 1e-30 / 1e-30 = 1
    EXPECT_EQ(b[8], 0);    // NaN stores as 0
    EXPECT_EQ(b[9], 255);
    EXPECT_EQ(b[10], 0);
}

// --------------------------------------------------------------------------- nothing lost

TEST_F(IoTest, FailedWritesLeaveTheTargetAndNoTemporary) {
    Image img(4, 4);
    const std::string precious = "precious bytes";
    std::ofstream(file("keep.xyz")) << precious;
    EXPECT_THROW(comp::write(img, file("keep.xyz")), comp::IoError);  // no writer for .xyz
    EXPECT_EQ(slurp(file("keep.xyz")), precious);

    std::ofstream(file("keep.png")) << precious;
    comp::WriteOptions bad;
    bad.data_type = "int7";
    EXPECT_THROW(comp::write(img, file("keep.png"), bad), comp::IoError);
    EXPECT_EQ(slurp(file("keep.png")), precious);

    try {
        comp::write(img, file("missing/dir/out.png"));
        FAIL();
    } catch (const comp::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
    }

    // A failure after the pixels are written (the target is a folder, so the rename
    // fails) removes the temporary.
    fs::create_directory(file("taken.png"));
    EXPECT_THROW(comp::write(img, file("taken.png")), comp::IoError);
    EXPECT_TRUE(fs::is_directory(file("taken.png")));
    fs::create_directory(file("taken.exr"));
    EXPECT_THROW(comp::write(img, file("taken.exr")), comp::IoError);
    EXPECT_EQ(leftovers(dir), std::vector<std::string>{});

    if (geteuid() != 0) {  // root writes anywhere
        fs::create_directory(file("ro"));
        fs::permissions(file("ro"), fs::perms::owner_read | fs::perms::owner_exec);
        EXPECT_THROW(comp::write(img, file("ro/out.png")), comp::IoError);
        fs::permissions(file("ro"), fs::perms::owner_all);
    }
}

// Writes past `bytes` fail while this lives, as they do on a full disk (EFBIG instead of
// ENOSPC; SIGXFSZ, which would end the process, is ignored meanwhile).
class FileSizeLimit {
  public:
    explicit FileSizeLimit(rlim_t bytes) : old_signal_(std::signal(SIGXFSZ, SIG_IGN)) {
        getrlimit(RLIMIT_FSIZE, &old_);
        rlimit r = old_;
        r.rlim_cur = bytes;
        setrlimit(RLIMIT_FSIZE, &r);
    }
    ~FileSizeLimit() {
        setrlimit(RLIMIT_FSIZE, &old_);
        std::signal(SIGXFSZ, old_signal_);
    }

  private:
    rlimit old_{};
    void (*old_signal_)(int);
};

// Pixels that do not compress away, so every format's file is several kilobytes.
Image noise_image(int w, int h) {
    Image img(w, h);
    std::uint32_t s = 1;
    for (std::size_t i = 0; i < img.pixel_count() * 4; ++i) {
        s = s * 1664525u + 1013904223u;
        img.pixels()[i] = float(s >> 8) / 16777216.f;
    }
    comp::premultiply(img.pixels(), img.pixel_count());
    return img;
}

// Expects `write` to fail as a full disk makes it fail wherever the space runs out, even
// in the last bytes a writer flushes as it closes: an IoError naming the target (not the
// temporary), the old file kept, no temporary left.
template <class Write>
void expect_full_disk_fails(const fs::path& dir, const std::string& target, Write write) {
    write();
    const std::uintmax_t whole = fs::file_size(target);
    ASSERT_GT(whole, 4096u) << target;
    for (std::uintmax_t limit : {whole / 2, whole - 1000, whole - 100, whole - 1}) {
        SCOPED_TRACE(target + " with room for " + std::to_string(limit) + " of " + std::to_string(whole) + " bytes");
        std::ofstream(target) << "old";
        try {
            FileSizeLimit full(limit);
            write();
            ADD_FAILURE() << "the write succeeded";
        } catch (const comp::IoError& e) {
            EXPECT_EQ(e.path(), target);
            EXPECT_EQ(std::string(e.what()).find(".tmp-"), std::string::npos) << e.what();
        }
        EXPECT_TRUE(slurp(target) == "old") << "the old file was replaced";
        EXPECT_EQ(leftovers(dir), std::vector<std::string>{});
    }
}

TEST_F(IoTest, AWriteThatRunsOutOfSpaceFailsAndKeepsTheOldFile) {
    const Image img = noise_image(64, 64);
    // TIFF is written by name (OpenImageIO 2.4's TIFF writer cannot write through comp's
    // checked file) and checked by reading it back; see oiio_io.cpp.
    for (const char* name : {"full.png", "full.jpg", "full.bmp", "full.exr", "full.tif"})
        expect_full_disk_fails(dir, file(name), [&] { comp::write(img, file(name)); });
    comp::WriteOptions f32;
    f32.data_type = "float";
    f32.compression = "none";
    expect_full_disk_fails(dir, file("full32.exr"), [&] { comp::write(img, file("full32.exr"), f32); });
    // ZIP through exr_write_zip.cpp, in bands that end inside its 16-row chunks.
    comp::WriteOptions zip32 = f32;
    zip32.compression = "zip";
    expect_full_disk_fails(dir, file("banded_zip.exr"), [&] {
        auto sink = comp::open_exr_band_sink(file("banded_zip.exr"), img.display(), img.data(), zip32);
        for (int y0 = 0; y0 < 64; y0 += 5) {
            const int y1 = std::min(64, y0 + 5);
            Image band(img.display(), Box{0, y0, 64, y1});
            for (int y = y0; y < y1; ++y) std::memcpy(band.row(y), img.row(y), 64 * 16);
            sink->write(band);
        }
        sink->commit();
    });
    expect_full_disk_fails(dir, file("banded.exr"), [&] {
        auto sink = comp::open_exr_band_sink(file("banded.exr"), img.display(), img.data(), f32);
        for (int y0 = 0; y0 < 64; y0 += 16) {
            Image band(img.display(), Box{0, y0, 64, y0 + 16});
            for (int y = y0; y < y0 + 16; ++y) std::memcpy(band.row(y), img.row(y), 64 * 16);
            sink->write(band);
        }
        sink->commit();
    });
}

// The band sink checks an output with write()'s checks: the same refusals, word for word.
TEST_F(IoTest, TheExrBandSinkRefusesWhatWriteRefusesInTheSameWords) {
    auto message = [](auto&& call) {
        try {
            call();
        } catch (const comp::IoError& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    comp::WriteOptions compression, integer, unknown_type, colorspace;
    compression.compression = "lzw";
    integer.data_type = "uint8";
    unknown_type.data_type = "int7";
    colorspace.colorspace = "no such space";
    const Box box{0, 0, 2, 2};
    for (const auto& [path, o] : {std::pair{file("x.exr"), compression}, {file("x.exr"), integer},
                                  {file("x.exr"), unknown_type}, {file("x.exr"), colorspace},
                                  {file("missing/x.exr"), comp::WriteOptions{}}}) {
        const std::string by_write = message([&] { comp::write(Image(box, box), path, o); });
        EXPECT_NE(by_write, "(no error)");
        EXPECT_EQ(message([&] { comp::open_exr_band_sink(path, box, box, o); }), by_write);
    }
    EXPECT_EQ(leftovers(dir), std::vector<std::string>{});
}

TEST_F(IoTest, SuccessfulWriteReplacesTheTargetWithReadableFile) {
    std::ofstream(file("out.png")) << "old";
    Image img(2, 2);
    comp::write(img, file("out.png"));
    EXPECT_EQ(read_raw<std::uint8_t>(file("out.png")).size(), 16u);
    EXPECT_EQ(leftovers(dir), std::vector<std::string>{});
    mode_t mask = umask(0);
    umask(mask);
    EXPECT_EQ(fs::status(file("out.png")).permissions() & fs::perms::all, fs::perms(0666 & ~mask));
}

TEST_F(IoTest, MissingInputIsAClearError) {
    try {
        comp::read(file("nothing.exr"));
        FAIL();
    } catch (const comp::IoError& e) {
        EXPECT_EQ(e.path(), file("nothing.exr"));
        EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
    }
}

// OpenEXR's ZIP encoding of a chunk's bytes (ImfZip.cpp): even-indexed bytes to the first
// half, odd to the second, then each byte stored as its difference from the one before
// (+128), then zlib.
std::vector<std::uint8_t> exr_zip_encode(const std::vector<std::uint8_t>& raw) {
    const std::size_t n = raw.size();
    std::vector<std::uint8_t> split(n);
    for (std::size_t i = 0; i < n; ++i) split[i % 2 ? (n + 1) / 2 + i / 2 : i / 2] = raw[i];
    for (std::size_t i = n; i-- > 1;) split[i] = std::uint8_t(split[i] - split[i - 1] + 128);
    libdeflate_compressor* c = libdeflate_alloc_compressor(4);
    std::vector<std::uint8_t> packed(libdeflate_zlib_compress_bound(c, n));
    packed.resize(libdeflate_zlib_compress(c, split.data(), n, packed.data(), packed.size()));
    libdeflate_free_compressor(c);
    return packed;
}

// Sizes around the SSE blocks (16 bytes for the running sum, 32 for the interleave), odd
// and even, and a chunk's worth.
TEST(ExrZip, InflateUndoesOpenEXRsEncodingAtEverySize) {
    comp::detail::ZipInflater zip;
    std::uint32_t seed = 7;
    for (std::size_t n : {1u, 2u, 3u, 15u, 16u, 17u, 31u, 32u, 33u, 47u, 64u, 1001u, 4096u, 61441u}) {
        std::vector<std::uint8_t> raw(n);
        for (auto& b : raw) b = std::uint8_t((seed = seed * 1664525u + 1013904223u) >> 24);
        const std::vector<std::uint8_t> packed = exr_zip_encode(raw);
        std::vector<std::uint8_t> out(n, 0xee);
        ASSERT_TRUE(zip.inflate(packed.data(), packed.size(), out.data(), n)) << n;
        EXPECT_EQ(out, raw) << n;
    }
}

// The writing side, both deflaters (ISA-L's, the default, and libdeflate's at a level): what
// deflate() stores inflates back (OpenEXR's encoding, as above, is what ZipInflater undoes),
// and bytes deflate cannot shrink are stored raw, as OpenEXR does (ISA-L's overflow of the
// n - 1 bytes it is given is that case, never a truncated stream).
TEST(ExrZip, DeflateIsUndoneByInflateAndStoresNoiseRaw) {
    comp::detail::ZipInflater inflater;
    for (const std::optional<int> level : {std::optional<int>(), std::optional<int>(4), std::optional<int>(0)}) {
        SCOPED_TRACE(level ? "libdeflate level " + std::to_string(*level) : std::string("ISA-L"));
        comp::detail::ZipDeflater deflater(level);
        std::uint32_t seed = 11;
        for (std::size_t n : {1u, 2u, 3u, 15u, 16u, 17u, 31u, 32u, 33u, 47u, 64u, 1001u, 4096u, 61441u, 1u << 20}) {
            for (bool noise : {false, true}) {
                std::vector<std::uint8_t> raw(n);
                for (std::size_t i = 0; i < n; ++i)
                    raw[i] = noise ? std::uint8_t((seed = seed * 1664525u + 1013904223u) >> 24) : std::uint8_t(i / 7);
                std::vector<std::uint8_t> packed;
                const std::size_t size = deflater.deflate(raw.data(), n, packed);
                ASSERT_LE(size, n) << n;
                if (size == n) {  // stored raw
                    EXPECT_TRUE(std::equal(raw.begin(), raw.end(), packed.begin())) << n;
                    if (n > 64 && level != 0) {
                        EXPECT_TRUE(noise) << n;
                    }
                    continue;
                }
                EXPECT_FALSE(noise && n > 64) << n;
                EXPECT_TRUE(level != 0) << n;  // level 0 stores: never smaller than the bytes
                std::vector<std::uint8_t> out(n, 0xee);
                ASSERT_TRUE(inflater.inflate(packed.data(), size, out.data(), n)) << n;
                EXPECT_EQ(out, raw) << n;
            }
        }
    }
}

TEST(ExrZip, ACorruptOrWrongSizedStreamIsRefused) {
    comp::detail::ZipInflater zip;
    std::vector<std::uint8_t> raw(1000, 42);
    std::vector<std::uint8_t> packed = exr_zip_encode(raw), out(1000);
    EXPECT_FALSE(zip.inflate(packed.data(), packed.size(), out.data(), 999));   // inflates to more
    EXPECT_FALSE(zip.inflate(packed.data(), packed.size() - 3, out.data(), 1000));  // truncated
    packed[packed.size() - 1] ^= 1;  // the Adler-32 no longer matches
    EXPECT_FALSE(zip.inflate(packed.data(), packed.size(), out.data(), 1000));
}

}  // namespace

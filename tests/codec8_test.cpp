// PNG and JPEG without OpenImageIO (libcomp/src/codec8.h): comp's own readers give the very
// floats the OpenImageIO path gave, bit for bit; the writers store what it stored except
// where the new encoder is correctly rounded and the old one was not; the sRGB encoder is
// correctly rounded for every float; options are honoured and bad ones named; and a PNG job
// never loads the OpenImageIO module.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <turbojpeg.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/error.h"
#include "comp/io.h"
#include "comp/stream.h"
// private: the old (OpenImageIO) path itself, the encoder's thresholds and the codecs, to
// compare one with the other
#include "src/atomic_file.h"
#include "src/codec8.h"
#include "src/color.h"
#include "src/io_policy.h"
#include "src/oiio_module.h"
#include "src/output_plan.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace fs = std::filesystem;
using comp::Box;
using comp::Image;
using comp::test::same_bits;

namespace {

class CodecTest : public ::testing::Test {
  protected:
    std::string file(const std::string& name) const { return folder.file(name); }
    const comp::test::TempDir folder{"comp-codec-test"};
};

// Writes raw stored values through OpenImageIO (unassociated alpha as given).
template <class T>
void write_oiio_raw(const std::string& path, int w, int h, int nch, const std::vector<T>& v) {
    OIIO::ImageSpec spec(w, h, nch, OIIO::BaseTypeFromC<T>::value);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out && out->open(path, spec)) << OIIO::geterror();
    ASSERT_TRUE(out->write_image(OIIO::BaseTypeFromC<T>::value, v.data()));
    ASSERT_TRUE(out->close());
}

template <class T>
std::vector<T> noise(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::vector<T> v(n);
    for (T& x : v) x = T(rng() >> 8);
    return v;
}

Image read_old(const std::string& path, comp::ReadReport& report) {
    return comp::detail::oiio().read(path, {}, report);
}

void expect_new_equals_old(const std::string& path) {
    comp::ReadReport old_report, new_report;
    const Image old_img = read_old(path, old_report);
    std::optional<Image> new_img = comp::detail::read_codec(path, {}, new_report);
    ASSERT_TRUE(new_img) << path << " was left to OpenImageIO";
    EXPECT_TRUE(same_bits(old_img, *new_img)) << path;
    EXPECT_EQ(old_report.channels, new_report.channels) << path;
    EXPECT_EQ(old_report.had_alpha, new_report.had_alpha) << path;
    EXPECT_EQ(old_report.unassociated, new_report.unassociated) << path;
    EXPECT_EQ(old_report.colorspace, new_report.colorspace) << path;
}

TEST_F(CodecTest, PngReadsAreTheOpenImageIOPathBitForBit) {
    // Every layout the fast path takes, 8 and 16 bits, with every code value present.
    const int w = 300, h = 233;  // odd sizes: rows that are not a multiple of anything
    for (int nch : {1, 2, 3, 4}) {
        const std::string p8 = file("n8_" + std::to_string(nch) + ".png");
        write_oiio_raw(p8, w, h, nch, noise<std::uint8_t>(std::size_t(w) * h * nch, 7u + nch));
        expect_new_equals_old(p8);
        const std::string p16 = file("n16_" + std::to_string(nch) + ".png");
        write_oiio_raw(p16, w, h, nch, noise<std::uint16_t>(std::size_t(w) * h * nch, 11u + nch));
        expect_new_equals_old(p16);
    }
    // The examples' pictures, as comp wrote them.
    int examples = 0;
    for (const auto& e : fs::directory_iterator(fs::path(COMP_SOURCE_DIR) / "docs" / "images"))
        if (e.path().extension() == ".png") expect_new_equals_old(e.path().string()), ++examples;
    EXPECT_GE(examples, 5);
}

TEST_F(CodecTest, PngReadsInOtherColourSpacesToo) {
    const std::string p = file("raw.png");
    write_oiio_raw(p, 64, 16, 4, noise<std::uint8_t>(64 * 16 * 4, 3));
    for (const char* cs : {"raw", "linear", "sRGB"}) {
        comp::ReadOptions o;
        o.colorspace = cs;
        comp::ReadReport r1, r2;
        const Image old_img = comp::detail::oiio().read(p, o, r1);
        std::optional<Image> new_img = comp::detail::read_codec(p, o, r2);
        ASSERT_TRUE(new_img);
        EXPECT_TRUE(same_bits(old_img, *new_img)) << cs;
    }
}

TEST_F(CodecTest, JpegReadsAreTheOpenImageIOPathBitForBit) {
    const int w = 257, h = 131;
    for (int nch : {1, 3}) {
        const std::string p = file("n" + std::to_string(nch) + ".jpg");
        // Smooth-ish content so the codec has something to keep.
        std::vector<std::uint8_t> v(std::size_t(w) * h * nch);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::uint8_t((i * 7 / nch + (i % 13) * 5) & 255);
        write_oiio_raw(p, w, h, nch, v);
        expect_new_equals_old(p);
    }
}

TEST_F(CodecTest, VariantsLeftToOpenImageIOStillRead) {
    // Interlaced PNG: the fast path declines it, comp::read still reads it (OpenImageIO).
    const std::string p = file("interlaced.png");
    OIIO::ImageSpec spec(16, 8, 4, OIIO::TypeDesc::UINT8);
    spec.attribute("png:interlace", 1);  // not honoured by every OpenImageIO; either way it reads
    auto out = OIIO::ImageOutput::create(p);
    ASSERT_TRUE(out && out->open(p, spec));
    auto v = noise<std::uint8_t>(16 * 8 * 4, 5);
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, v.data()) && out->close());
    comp::ReadReport r;
    EXPECT_TRUE(same_bits(comp::read(p), read_old(p, r)));
}

// The float image through both writers, decoded back to stored bytes.
std::vector<std::uint8_t> stored(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in);
    std::vector<std::uint8_t> v(std::size_t(in->spec().image_pixels()) * in->spec().nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, in->spec().nchannels, OIIO::TypeDesc::UINT8, v.data()));
    return v;
}

TEST_F(CodecTest, PngWritesStoreWhatTheOpenImageIOPathStoredOrTheCorrectlyRoundedByte) {
    std::mt19937 rng(1);
    const Image img = comp::test::random_image(rng, Box{0, 0, 301, 97}, Box{-3, 5, 250, 120});
    comp::write(img, file("new.png"));
    const comp::detail::OutputPlan plan = comp::detail::plan_output(file("old.png"), {});
    {
        comp::detail::AtomicFile f(file("old.png"));
        comp::WriteReport report;
        comp::detail::oiio().write(img, plan, f, report);
        f.commit();
    }
    const auto a = stored(file("new.png")), b = stored(file("old.png"));
    ASSERT_EQ(a.size(), b.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_LE(std::abs(int(a[i]) - int(b[i])), 1) << i;
        differ += a[i] != b[i];
    }
    EXPECT_LT(differ, a.size() / 10000 + 2);  // only values within float rounding of a tie
}

// The exact sRGB encoding of x (the curve OpenColorIO's built-in sRGB uses), in long double.
long double srgb_encode_exact(long double x) {
    const long double g = 2.4L, o = 0.055L, yb = o / (g - 1);
    const long double slope = yb / std::pow((yb + o) / (1 + o), g);
    const long double xb = yb / slope;
    return x < xb ? x * slope : (1 + o) * std::pow(x, 1 / g) - o;
}

TEST(SrgbEncoder, EveryFloatNearEveryTieIsCorrectlyRounded) {
    const std::vector<float> t = comp::detail::exponent_thresholds(2.4, 0.055);
    ASSERT_EQ(t.size(), 255u);
    comp::detail::SampleEncoder enc("sRGB", comp::detail::DataType::UInt8, 4);
    std::vector<float> px;
    std::vector<float> refs;
    for (int k = 0; k < 255; ++k) {
        // Each threshold is the exact boundary: its float reaches the half code, the one
        // below does not (so, the step function being monotone, every float is right).
        EXPECT_GE(255 * srgb_encode_exact(t[k]), k + 0.5L) << k;
        EXPECT_LT(255 * srgb_encode_exact(std::nextafter(t[k], 0.f)), k + 0.5L) << k;
        float x = t[k];
        for (int i = 0; i < 512; ++i) x = std::nextafter(x, 0.f);
        for (int i = 0; i < 1024; ++i, x = std::nextafter(x, 2.f)) px.insert(px.end(), {x, x, x, 1.f});
    }
    std::vector<std::uint8_t> out(px.size());
    enc.encode(px.data(), px.size() / 4, out.data());
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < px.size(); i += 4) {
        const long double e = 255 * srgb_encode_exact(px[i]);
        wrong += out[i] != std::uint8_t(std::floor(e + 0.5L));
    }
    EXPECT_EQ(wrong, 0u) << "of " << px.size() / 4 << " floats within 512 ulps of a tie";
}

// The correctly rounded code of a straight linear value, by the exact encoding of the curve
// as the config states it (gamma 2.4 and offset 0.055 as doubles: within a few ulps of a
// tie, the last digits of the parameters decide).
int srgb_code_exact(long double v) {
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    const long double g = 2.4, o = 0.055, yb = o / (g - 1), slope = yb / std::pow((yb + o) / (1 + o), g);
    const long double e = v < yb / slope ? v * slope : (1 + o) * std::pow(v, 1 / g) - o;
    return int(std::floor(255 * e + 0.5L));
}

// The recomputation's half: encode_exact stores the correctly rounded code of doubles within a
// few ulps of every code's tie; and near_ties lists every pixel near a threshold whose exact
// value, anywhere within the error bound, could store another code (checked at the corners of
// that box, the code being monotone in colour and in 1 / alpha), at two alphas.
TEST(SrgbEncoder, NearTiesAreListedAndExactValuesRoundCorrectlyAtEveryTie) {
    comp::detail::SampleEncoder enc("sRGB", comp::detail::DataType::UInt8, 4);
    const std::vector<float> t = comp::detail::exponent_thresholds(2.4, 0.055);
    const long double g = 2.4, o = 0.055, yb = o / (g - 1), slope = yb / std::pow((yb + o) / (1 + o), g);
    std::size_t wrong = 0;
    for (int k = 0; k < 255; ++k) {
        const long double y = (k + 0.5L) / 255, tie = y < yb ? y / slope : std::pow((y + o) / (1 + o), g);
        double d = double(tie);
        for (int i = 0; i < 8; ++i) d = std::nextafter(d, 0.0);
        for (int i = 0; i < 16; ++i, d = std::nextafter(d, 2.0)) {
            const double px[4] = {d, d, d, 1};
            std::uint8_t out[4];
            enc.encode_exact(px, out);
            wrong += out[0] != srgb_code_exact(d);
        }
    }
    EXPECT_EQ(wrong, 0u) << "doubles within 8 ulps of a tie";
    // The bench chain's bound (comp -v's StreamExact, 8 layers), and a coarser absolute one.
    const comp::ErrorTerms bounds[] = {{1.7e-6, 4.5e-6, 7e-10, 1.4e-6, 7e-10}, {0, 0, 3e-6, 0, 3e-6}};
    std::size_t missed = 0, listed = 0, checked = 0;
    for (const comp::ErrorTerms& e : bounds)
        for (const float alpha : {1.f, 0.375f}) {
            std::vector<float> px;
            // Around each threshold: its 16 nearest floats, and steps of 2e-7 to +-1.3e-5 (past
            // the bound's reach, so that some pixels are not listed and the check bites).
            for (int k = 0; k < 255; ++k) {
                float x = t[std::size_t(k)];
                for (int i = 0; i < 8; ++i) x = std::nextafter(x, 0.f);
                std::vector<float> xs;
                for (int i = 0; i < 16; ++i, x = std::nextafter(x, 2.f)) xs.push_back(x);
                for (int j = -64; j < 64; ++j) xs.push_back(t[std::size_t(k)] + float(j) * 2e-7f);
                for (float v : xs)
                    if (v > 0) px.insert(px.end(), {v * alpha, v * alpha, v * alpha, alpha});
            }
            const std::size_t n = px.size() / 4;
            std::vector<std::uint8_t> out(px.size());
            enc.encode(px.data(), n, out.data());
            std::vector<int> near;
            enc.near_ties(px.data(), n, out.data(), e, near);
            std::vector<bool> is_near(n);
            for (int i : near) is_near[std::size_t(i)] = true;
            listed += near.size();
            for (std::size_t i = 0; i < n; ++i) {
                if (is_near[i]) continue;
                // The box the exact value lies in: |c' - c| <= r c + s a + t, |a' - a| <= rho a + ta.
                const long double c = px[i * 4], a = px[i * 4 + 3];
                const long double ea = (e.alpha_relative * a + e.alpha_absolute) / (1 - e.alpha_relative);
                const long double ec = (e.colour_relative * c + e.colour_alpha * (a + ea) + e.colour_absolute) /
                                       (1 - e.colour_relative);
                const int lo = srgb_code_exact((c - ec) / std::min(a + ea, 1.0L));
                const int hi = srgb_code_exact((c + ec) / std::min(a - ea, 1.0L));
                missed += lo != out[i * 4] || hi != out[i * 4];
                ++checked;
            }
        }
    EXPECT_EQ(missed, 0u) << "of " << checked << " pixels not listed (" << listed << " listed)";
    EXPECT_GT(checked, listed / 2) << "a bound that lists everything proves nothing";
}

// The raw 8-bit path (no transfer curve, premultiplied codes; a TIFF with associated alpha
// read and written in the working space): every code c decodes to c * (1/255) in float, as
// SampleDecoder does, comp's over composites, quantize stores. Exhaustively, for every
// premultiplied A (colour <= alpha) and every B colour (and so every alpha pair), the byte is
// the correctly rounded code of the exact result A + (255 - Aa) * B / 255. That value is an
// integer over 255, never within 0.5 / 255 of a tie, and float32's error is far inside that:
// this test is the proof that no case misses.
TEST(EightBit, OverIsCorrectlyRoundedForEveryPremultipliedPairOnTheRawPath) {
    std::int64_t wrong = 0, checked = 0;
    for (int aa = 0; aa < 256; ++aa) {
        // One image per alpha of A: x is B's code (colour = alpha = x), y is A's colour code.
        Image a(Box{0, 0, 256, aa + 1}, Box{0, 0, 256, aa + 1}), b(a.display(), a.data());
        for (int ac = 0; ac <= aa; ++ac)
            for (int bc = 0; bc < 256; ++bc) {
                const float av = float(ac) * (1.f / 255.f), aav = float(aa) * (1.f / 255.f);
                const float bv = float(bc) * (1.f / 255.f);
                float* pa = a.pixel(bc, ac);
                float* pb = b.pixel(bc, ac);
                pa[0] = pa[1] = pa[2] = av, pa[3] = aav;
                pb[0] = pb[1] = pb[2] = pb[3] = bv;
            }
        const Image out = comp::over(a, b);
        for (int ac = 0; ac <= aa; ++ac)
            for (int bc = 0; bc < 256; ++bc) {
                const float* p = out.pixel(bc, ac);
                const int colour = (2 * (255 * ac + (255 - aa) * bc) + 255) / 510;
                const int alpha = (2 * (255 * aa + (255 - aa) * bc) + 255) / 510;
                wrong += comp::detail::quantize<std::uint8_t>(p[0], 255.0) != colour;
                wrong += comp::detail::quantize<std::uint8_t>(p[3], 255.0) != alpha;
                ++checked;
            }
    }
    EXPECT_EQ(checked, 256 * 257 / 2 * 256);
    EXPECT_EQ(wrong, 0) << "of " << checked << " (A, B) pairs";
}

// 8-bit RGBA codes served as a PNG source serves them: decoded by SampleDecoder, with its
// exact values (the near-tie recomputation reads those).
class CodeSource : public comp::BandSource {
  public:
    CodeSource(std::vector<std::uint8_t> codes, int w, int h, const std::string& colorspace, bool exact = true)
        : codes_(std::move(codes)), box_{0, 0, w, h}, decoder_(colorspace, 8), exact_(exact) {}
    Box display() const override { return box_; }
    Box data() const override { return box_; }
    void read(Image& band) override {
        for (int y = band.data().y0; y < band.data().y1; ++y)
            decoder_.decode(codes_.data() + std::size_t(y) * box_.width() * 4, 4, std::size_t(box_.width()), band.row(y));
    }
    const comp::ExactValues* exact_values() const override { return exact_ ? decoder_.exact_values() : nullptr; }

  private:
    std::vector<std::uint8_t> codes_;
    Box box_;
    comp::detail::SampleDecoder decoder_;
    bool exact_;  // false: as a source whose floats are all there is (no recomputation)
};

// Keeps the rows a codec sink writes.
class KeptRows : public comp::detail::RowWriter {
  public:
    KeptRows(std::vector<std::uint8_t>& rows, std::size_t bytes) : rows_(rows), bytes_(bytes) {}
    void write_row(const void* samples) override {
        const auto* p = static_cast<const std::uint8_t*>(samples);
        rows_.insert(rows_.end(), p, p + bytes_);
    }
    void finish() override {}

  private:
    std::vector<std::uint8_t>& rows_;
    std::size_t bytes_;
};

// `A over B` streamed to 8-bit RGBA in the working space (no transfer curve) the way the comp
// command streams a PNG chain, for one alpha pair and every pair of colour codes (x: B's code,
// y: A's; green and blue take them swapped and inverted), against the exact answer in
// integers: straight colour N / D rounded, N = cA aA 255 + cB aB (255 - aA),
// D = aA 255 + aB (255 - aA), alpha D / 255 rounded. Returns the wrong bytes; `ties` counts
// exact ties (2N = (2k + 1) D), where either neighbour is right. `exact`: the sources give
// their exact values (as PNG sources do).
std::int64_t wrong_over_bytes(int aA, int aB, std::int64_t& ties, bool exact = true) {
    const std::string space = comp::detail::working_space();
    std::vector<std::uint8_t> a(256 * 256 * 4), b(a.size());
    auto channel = [](int c, int x, int y) { return c == 0 ? y : c == 1 ? x : 255 - y; };
    auto other = [](int c, int x, int y) { return c == 0 ? x : c == 1 ? y : 255 - x; };
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            std::uint8_t* pa = &a[std::size_t(y * 256 + x) * 4];
            std::uint8_t* pb = &b[std::size_t(y * 256 + x) * 4];
            for (int c = 0; c < 3; ++c) pa[c] = std::uint8_t(channel(c, x, y)), pb[c] = std::uint8_t(other(c, x, y));
            pa[3] = std::uint8_t(aA), pb[3] = std::uint8_t(aB);
        }
    CodeSource sa(a, 256, 256, space, exact), sb(b, 256, 256, space, exact);
    Image band_a(sa.display(), Box{}), band_b(sb.display(), Box{});
    comp::Graph g;
    const comp::NodeId root =
        g.binary(comp::BinaryOp::Over, g.input_band(band_a, sa.data(), "A"), g.input_band(band_b, sb.data(), "B"));
    comp::detail::OutputPlan plan;
    plan.path = "memory.png", plan.ext = "png", plan.type = comp::detail::DataType::UInt8;
    plan.colorspace = space, plan.channels = 4, plan.associated = false;
    std::vector<std::uint8_t> out;
    auto sink = comp::detail::open_row_sink(plan, sa.display(), std::make_unique<KeptRows>(out, 256 * 4));
    comp::stream(g, root, {{&sa, &band_a}, {&sb, &band_b}}, *sink);
    sink->commit();
    std::int64_t wrong = 0;
    const std::int64_t D = std::int64_t(aA) * 255 + std::int64_t(aB) * (255 - aA);
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            const std::uint8_t* o = &out[std::size_t(y * 256 + x) * 4];
            wrong += o[3] != (2 * D + 255) / 510;
            for (int c = 0; c < 3; ++c) {
                const std::int64_t N = std::int64_t(channel(c, x, y)) * aA * 255 + std::int64_t(other(c, x, y)) * aB * (255 - aA);
                const std::int64_t want = D == 0 ? 0 : (2 * N + D) / (2 * D);
                const bool tie = D > 0 && (2 * N) % (2 * D) == D;
                ties += tie;
                wrong += o[c] != want && !(tie && o[c] == want - 1);
            }
        }
    return wrong;
}

// Every 8-bit straight (unassociated, PNG) pair of A over B on the raw path is the correctly
// rounded code of the exact composite. Here the alphas 0-3, 252-255 and every 17th; all 65,536
// alpha pairs (4.3e9 pixel pairs, some minutes) with COMP_EVERY_ALPHA_PAIR=1, as
// tests/bench/results.md reports. Without the near-tie recomputation some bytes are wrong
// (the float32 composite lies within its rounding of a tie), so the test can fail.
TEST(EightBit, StreamedOverIsCorrectlyRoundedForEveryStraightPairOnTheRawPath) {
    std::vector<int> alphas;
    const bool every = std::getenv("COMP_EVERY_ALPHA_PAIR") != nullptr;
    for (int v = 0; v < 256; ++v)
        if (every || v < 4 || v > 251 || v % 17 == 0) alphas.push_back(v);
    std::int64_t wrong = 0, ties = 0, pairs = 0;
    for (int aA : alphas) {
        for (int aB : alphas) {
            const std::int64_t w = wrong_over_bytes(aA, aB, ties);
            EXPECT_EQ(w, 0) << "alpha pair " << aA << ", " << aB;
            wrong += w;
            ++pairs;
        }
        if (every)  // a run of some minutes says how far it got
            std::printf("A's alpha %d: every B alpha done, %lld wrong so far\n", aA, static_cast<long long>(wrong)),
                std::fflush(stdout);
    }
    std::printf("%lld alpha pairs x 65536 colour pairs x 3 channels: %lld wrong, %lld exact ties\n",
                static_cast<long long>(pairs), static_cast<long long>(wrong), static_cast<long long>(ties));
    EXPECT_EQ(wrong, 0);
    // Of the pairs above, these two are where the float32 composite alone misses.
    const std::int64_t float_wrong = wrong_over_bytes(253, 254, ties, false) + wrong_over_bytes(1, 254, ties, false);
    EXPECT_GT(float_wrong, 0) << "the float32 composite alone, rounded correctly, misses some";
}

TEST(SrgbEncoder, EdgesAndAlpha) {
    comp::detail::SampleEncoder enc("sRGB", comp::detail::DataType::UInt8, 4);
    const float nan = std::nanf(""), inf = INFINITY;
    const float px[] = {0.f, -1.f, nan, 1.f, 1.f, 2.f, inf, 0.5f, 0.25f, 0.25f, 0.25f, 2.f, 1e-30f, 0.f, 0.f, 1e-30f};
    std::uint8_t out[16];
    enc.encode(px, 4, out);
    EXPECT_EQ(std::vector<int>(out, out + 4), (std::vector<int>{0, 0, 0, 255}));  // negative, NaN: 0
    EXPECT_EQ(std::vector<int>(out + 4, out + 8), (std::vector<int>{255, 255, 255, 128}));  // c/a = 2, 4, inf
    // alpha 2 divides as 1: colour 0.25 over black, alpha stored as 255
    EXPECT_EQ(out[11], 255);
    EXPECT_EQ(out[8], std::uint8_t(std::floor(255 * srgb_encode_exact(0.25L) + 0.5L)));
    EXPECT_EQ(out[12], 255);  // 1e-30 / 1e-30 = 1
}

TEST(SrgbDecoder, TableIsWhatOpenColorIOGivesForEveryCode) {
    // The table path (8-bit, sRGB) against OpenColorIO applied to v * (1/255) directly.
    std::vector<std::uint8_t> codes(256 * 4);
    for (int v = 0; v < 256; ++v) codes[v * 4] = codes[v * 4 + 1] = codes[v * 4 + 2] = std::uint8_t(v), codes[v * 4 + 3] = 255;
    std::vector<float> got(256 * 4), want(256 * 4);
    comp::detail::SampleDecoder("sRGB", 8).decode(codes.data(), 4, 256, got.data());
    for (int i = 0; i < 256 * 4; ++i) want[i] = float(codes[i]) * (1.0f / 255);
    comp::color::convert(want.data(), 256, "sRGB", "linear");
    EXPECT_EQ(0, std::memcmp(got.data(), want.data(), got.size() * 4));
}

TEST_F(CodecTest, PngOptionsAreHonouredAndBadOnesNamed) {
    Image img(Box{0, 0, 128, 64}, Box{0, 0, 128, 64});  // smooth: something to compress
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 128; ++x) {
            float* p = img.pixel(x, y);
            p[0] = x / 128.f, p[1] = y / 64.f, p[2] = 0.25f, p[3] = 1.f;
        }
    comp::WriteOptions fast, small;
    fast.compression = "zip:0";
    small.compression = "zip:9";
    small.png_filter = "all";
    comp::write(img, file("fast.png"), fast);
    comp::write(img, file("small.png"), small);
    EXPECT_GT(fs::file_size(file("fast.png")), fs::file_size(file("small.png")));
    EXPECT_TRUE(same_bits(comp::read(file("fast.png")), comp::read(file("small.png"))));
    comp::WriteOptions bad;
    bad.compression = "zip:12";
    EXPECT_THROW(comp::write(img, file("bad.png"), bad), comp::IoError);
    bad = {};
    bad.png_filter = "diagonal";
    try {
        comp::write(img, file("bad.png"), bad);
        FAIL();
    } catch (const comp::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("diagonal"), std::string::npos);
    }
    EXPECT_FALSE(fs::exists(file("bad.png")));
}

int jpeg_subsampling(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<unsigned char> b((std::istreambuf_iterator<char>(in)), {});
    tjhandle h = tjInitDecompress();
    int w, hh, s, cs;
    tjDecompressHeader3(h, b.data(), b.size(), &w, &hh, &s, &cs);
    tjDestroy(h);
    return s;
}

// A JPEG input holds its file and one row of samples, not its decoded frame; the rows come
// out as a whole-image read gives them.
TEST_F(CodecTest, JpegSourcesStreamByRows) {
    const int w = 512, h = 384;
    std::vector<std::uint8_t> v(std::size_t(w) * h * 3);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::uint8_t((i / 3 % w + i / (3 * w)) & 255);
    write_oiio_raw(file("s.jpg"), w, h, 3, v);
    comp::ReadReport report;
    std::unique_ptr<comp::BandSource> source = comp::detail::open_codec_source(file("s.jpg"), {}, &report);
    ASSERT_TRUE(source);
    EXPECT_LT(source->resident_bytes(), fs::file_size(file("s.jpg")) + std::size_t(w) * 3 * 2);
    const Image whole = comp::read(file("s.jpg"));
    for (int y0 = 0; y0 < h; y0 += 100) {
        Image band(source->display(), Box{0, y0, w, std::min(h, y0 + 100)});
        source->read(band);
        for (int y = band.data().y0; y < band.data().y1; ++y)
            ASSERT_EQ(std::memcmp(band.row(y), whole.row(y), std::size_t(w) * 16), 0) << y;
    }
}

TEST_F(CodecTest, JpegQualityAndSubsamplingAreHonoured) {
    std::mt19937 rng(3);
    const Image img = comp::test::random_image(rng, Box{0, 0, 96, 64}, Box{0, 0, 96, 64});
    comp::WriteOptions lo, hi;
    lo.quality = 20;
    hi.quality = 100;
    hi.subsampling = "444";
    comp::write(img, file("lo.jpg"), lo);
    comp::write(img, file("hi.jpg"), hi);
    EXPECT_LT(fs::file_size(file("lo.jpg")), fs::file_size(file("hi.jpg")));
    EXPECT_EQ(jpeg_subsampling(file("lo.jpg")), TJSAMP_420);
    EXPECT_EQ(jpeg_subsampling(file("hi.jpg")), TJSAMP_444);
    comp::WriteOptions bad;
    bad.quality = 0;
    EXPECT_THROW(comp::write(img, file("bad.jpg"), bad), comp::IoError);
    bad = {};
    bad.subsampling = "411";
    EXPECT_THROW(comp::write(img, file("bad.jpg"), bad), comp::IoError);
    EXPECT_FALSE(fs::exists(file("bad.jpg")));
}

TEST_F(CodecTest, BandSinkWritesWhatWriteWrites) {
    std::mt19937 rng(4);
    const Box display{0, 0, 90, 70}, data{-5, 3, 80, 77};
    const Image img = comp::test::random_image(rng, display, data);
    comp::write(img, file("whole.png"));
    auto sink = comp::open_band_sink(file("bands.png"), display, data);
    for (int y = data.y0; y < data.y1; y += 16) {
        Image band(display, Box{data.x0, y, data.x1, std::min(y + 16, data.y1)});
        for (int r = band.data().y0; r < band.data().y1; ++r)
            std::memcpy(band.row(r), img.row(r), std::size_t(data.width()) * 16);
        sink->write(band);
    }
    EXPECT_FALSE(fs::exists(file("bands.png")));  // only on commit
    sink->commit();
    EXPECT_EQ(comp::test::slurp(file("whole.png")), comp::test::slurp(file("bands.png")));
}

// Outputs of inputs without alpha stream: a JPEG (which stores no alpha) as any other; a PNG,
// which drops alpha when it is 1 over the whole frame, keeps its bands encoded (4 bytes a
// pixel, not 16) and decides at commit. Both write what write() of the whole image writes:
// opaque or not, a data window short of the frame, 16-bit, dithered.
TEST_F(CodecTest, OutputsOfInputsWithoutAlphaStreamAndWriteWhatWriteWrites) {
    struct Case {
        const char* name;
        bool opaque;
        Box data;
        const char* type;
        bool dither;
    };
    const Box display{0, 0, 300, 200};
    const Case cases[] = {{"opaque", true, display, "", false},     {"translucent", false, display, "", false},
                          {"short", true, {0, 10, 300, 200}, "", false}, {"wide", true, {-4, -3, 305, 204}, "", false},
                          {"sixteen", true, display, "uint16", false},   {"dithered", true, display, "", true}};
    for (const Case& c : cases) {
        std::mt19937 rng(5);
        Image img = comp::test::random_image(rng, display, c.data);
        for (int y = c.data.y0; y < c.data.y1; ++y)
            for (int x = c.data.x0; x < c.data.x1; ++x) {
                comp::Pixel p = img.at(x, y);
                const float a = c.opaque || x != 7 ? 1.f : 0.5f;
                img.set(x, y, {p[0] * a, p[1] * a, p[2] * a, a});
            }
        comp::WriteOptions no_alpha;
        no_alpha.inputs_alpha = false;
        no_alpha.data_type = c.type;
        no_alpha.dither = c.dither;
        for (const char* ext : {"png", "jpg"}) {
            if (std::string(ext) == "jpg" && std::string(c.type) == "uint16") continue;
            const std::string whole = std::string(c.name) + "-whole." + ext, bands = std::string(c.name) + "-bands." + ext;
            comp::WriteReport expected;
            comp::write(img, file(whole), no_alpha, expected);
            auto sink = comp::open_band_sink(file(bands), display, c.data, no_alpha);
            for (int y = c.data.y0; y < c.data.y1; y += 16) {
                Image band(display, Box{c.data.x0, y, c.data.x1, std::min(y + 16, c.data.y1)});
                for (int r = band.data().y0; r < band.data().y1; ++r)
                    std::memcpy(band.row(r), img.row(r), std::size_t(c.data.width()) * 16);
                sink->write(band);
            }
            EXPECT_LE(sink->resident_bytes(), std::size_t(display.area()) * 8) << c.name << " " << ext << ": not floats";
            EXPECT_FALSE(fs::exists(file(bands)));  // only on commit
            sink->commit();
            EXPECT_EQ(sink->report().channels, expected.channels) << c.name << " " << ext;
            EXPECT_EQ(sink->report().losses(), expected.losses()) << c.name << " " << ext;
            EXPECT_TRUE(comp::test::slurp(file(whole)) == comp::test::slurp(file(bands))) << c.name << " " << ext;
            for (const auto& entry : fs::directory_iterator(fs::path(file(bands)).parent_path()))
                EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path() << " left behind";
        }
        if (c.opaque && c.data.contains(display)) {
            comp::WriteReport r;
            comp::write(img, file("check.png"), no_alpha, r);
            EXPECT_EQ(r.channels, 3) << c.name << ": an opaque frame is written RGB";
        }
    }
}

// Values outside [0, 1] that an 8-bit PNG or JPEG clamps are said by a band sink as by
// write(), and refused with strict, which then leaves no file.
TEST_F(CodecTest, ABandSinkReportsWhatItClampedAndStrictRefusesIt) {
    const Box display{0, 0, 40, 30};
    Image img(display, display);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) img.set(x, y, {x < 10 ? 2.f : 0.5f, y < 3 ? -0.25f : 0.25f, 0.5f, 1.f});
    for (const char* ext : {"png", "jpg"}) {
        comp::WriteReport whole;
        comp::write(img, file(std::string("whole.") + ext), {}, whole);
        ASSERT_GT(whole.clamped, 0) << ext;
        auto write_bands = [&](const std::string& name, const comp::WriteOptions& wo) {
            auto sink = comp::open_band_sink(file(name), display, display, wo);
            for (int y = 0; y < 30; y += 8) {
                Image band(display, Box{0, y, 40, std::min(y + 8, 30)});
                for (int r = band.data().y0; r < band.data().y1; ++r) std::memcpy(band.row(r), img.row(r), 40 * 16);
                sink->write(band);
            }
            sink->commit();
            return sink->report();
        };
        const comp::WriteReport banded = write_bands(std::string("bands.") + ext, {});
        EXPECT_EQ(banded.clamped, whole.clamped) << ext;
        EXPECT_EQ(banded.data_type, "uint8") << ext;
        EXPECT_EQ(banded.losses(), whole.losses()) << ext;
        comp::WriteOptions strict;
        strict.strict = true;
        EXPECT_THROW(write_bands(std::string("strict.") + ext, strict), comp::IoError) << ext;
        EXPECT_FALSE(fs::exists(file(std::string("strict.") + ext))) << ext;
    }
}

std::vector<unsigned char> read_oiio_bytes(const std::string& path) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in || in->spec().nchannels != 4) return {};
    std::vector<unsigned char> v(std::size_t(in->spec().width) * std::size_t(in->spec().height) * 4);
    in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, v.data());
    return v;
}

// Pixels of comp_bench's 8-layer PNG chain (tests/bench, `--only pngchain`) where the float32
// composite of the decoded layers lands on the wrong side of a rounding tie: each row is one
// pixel's eight layers, L1 (top) to L8, as straight sRGB RGBA bytes.
constexpr unsigned char near_tie_stacks[][32] = {
    {225, 170, 219, 64, 217, 95, 152, 55, 0, 0, 0, 0, 195, 149, 208, 217, 0, 0, 0, 0, 202, 126, 176, 148, 0, 0, 0, 0, 216, 58, 170, 249},
    {225, 170, 219, 32, 217, 97, 152, 73, 0, 0, 0, 0, 195, 150, 208, 206, 0, 0, 0, 0, 203, 127, 176, 116, 0, 0, 0, 0, 217, 60, 169, 216},
    {220, 172, 224, 206, 0, 0, 0, 0, 210, 55, 224, 61, 189, 152, 213, 200, 0, 0, 0, 0, 197, 129, 182, 81, 0, 0, 0, 0, 212, 65, 176, 255},
    {222, 176, 222, 145, 0, 0, 0, 0, 212, 69, 223, 4, 191, 156, 211, 255, 177, 113, 221, 85, 0, 0, 0, 0, 0, 0, 0, 0, 213, 77, 174, 203},
    {222, 176, 222, 145, 0, 0, 0, 0, 212, 69, 223, 4, 191, 157, 211, 255, 177, 114, 221, 89, 0, 0, 0, 0, 0, 0, 0, 0, 213, 77, 174, 197},
    {222, 176, 222, 145, 0, 0, 0, 0, 212, 70, 223, 4, 191, 157, 211, 255, 177, 114, 221, 98, 0, 0, 0, 0, 0, 0, 0, 0, 213, 77, 174, 200},
    {236, 176, 207, 70, 228, 108, 132, 113, 226, 71, 208, 81, 208, 157, 195, 255, 195, 115, 205, 103, 0, 0, 0, 0, 171, 95, 200, 243, 228, 79, 153, 125},
    {245, 177, 195, 245, 238, 109, 109, 150, 236, 72, 196, 217, 0, 0, 0, 0, 207, 115, 193, 115, 225, 136, 142, 255, 0, 0, 0, 0, 238, 80, 134, 90},
    {244, 177, 197, 219, 237, 110, 112, 44, 235, 74, 198, 170, 0, 0, 0, 0, 205, 116, 195, 103, 224, 137, 145, 255, 183, 97, 189, 22, 236, 81, 137, 118},
    {228, 177, 215, 18, 220, 110, 146, 253, 219, 74, 216, 151, 0, 0, 0, 0, 185, 116, 214, 159, 206, 137, 171, 255, 159, 98, 209, 103, 220, 81, 165, 105},
    {243, 178, 198, 173, 0, 0, 0, 0, 234, 76, 199, 138, 0, 0, 0, 0, 204, 117, 197, 68, 223, 138, 147, 255, 181, 99, 191, 56, 235, 83, 139, 116},
    {204, 178, 238, 90, 194, 112, 182, 9, 192, 77, 239, 98, 169, 159, 229, 128, 151, 118, 237, 48, 178, 138, 201, 14, 115, 99, 233, 126, 194, 84, 196, 110}
};

// The bench's reference (docs/numerical-policy.md, "Correctly rounded 8-bit output"): the
// bytes decoded exactly (the IEC 61966-2-1 curve, in double), premultiplied, composited in
// double, unpremultiplied, encoded exactly and rounded to nearest.
double srgb_decode_exact(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
double srgb_encode_exact(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }

std::array<int, 4> reference_bytes(const unsigned char* stack) {
    double acc[4] = {};
    for (int k = 7; k >= 0; --k) {
        const unsigned char* b = stack + 4 * k;
        const double a = b[3] / 255.0, f = 1 - a;
        for (int c = 0; c < 3; ++c) acc[c] = srgb_decode_exact(b[c] / 255.0) * a + f * acc[c];
        acc[3] = a + f * acc[3];
    }
    std::array<int, 4> out{};
    for (int c = 0; c < 3; ++c) out[std::size_t(c)] = int(std::lround(srgb_encode_exact(std::min(acc[c] / acc[3], 1.0)) * 255));
    out[3] = int(std::lround(acc[3] * 255));
    return out;
}

// The chain streamed to a PNG (the comp command's path), by default and in Float64 mode:
// near-tie pixels are recomputed in double from the layers' exact values, so every byte is
// the reference's; the same chain's float32 result written whole (no exact values to
// recompute from) misses some of them.
TEST_F(CodecTest, NearTiePixelsOfAPngChainAreCorrectlyRounded) {
    const int n = int(std::size(near_tie_stacks));
    for (int k = 0; k < 8; ++k) {
        std::vector<unsigned char> v;
        for (int i = 0; i < n; ++i) v.insert(v.end(), near_tie_stacks[i] + 4 * k, near_tie_stacks[i] + 4 * k + 4);
        write_oiio_raw(file("L" + std::to_string(k) + ".png"), n, 1, 4, v);
    }
    // The chain streamed to a PNG as the comp command streams it, nested either way (the
    // command's parser nests to the left, (L0 over L1) over L2 ...).
    auto stream_chain = [&](const std::string& out, comp::Precision precision, bool left) {
        std::vector<std::unique_ptr<comp::BandSource>> sources;
        std::vector<Image> bands(8);
        comp::Graph g;
        std::vector<comp::NodeId> in;
        for (int k = 0; k < 8; ++k) {
            sources.push_back(comp::open_band_source(file("L" + std::to_string(k) + ".png")));
            bands[std::size_t(k)] = Image(sources.back()->display(), Box{});
            in.push_back(g.input_band(bands[std::size_t(k)], sources.back()->data(), "L" + std::to_string(k)));
        }
        comp::NodeId root = left ? in[0] : in[7];
        if (left)
            for (int k = 1; k < 8; ++k) root = g.binary(comp::BinaryOp::Over, root, in[std::size_t(k)]);
        else
            for (int k = 6; k >= 0; --k) root = g.binary(comp::BinaryOp::Over, in[std::size_t(k)], root);
        std::vector<comp::StreamInput> streamed;
        for (int k = 0; k < 8; ++k) streamed.push_back({sources[std::size_t(k)].get(), &bands[std::size_t(k)]});
        auto sink = comp::open_band_sink(file(out), g.display(root), g.extent(root));
        comp::EvalOptions options;
        options.precision = precision;
        comp::stream(g, root, streamed, *sink, options);
    };
    const std::vector<std::string> streamed_outputs{"default_left.png", "default_right.png", "float64.png"};
    stream_chain(streamed_outputs[0], comp::Precision::Float32, true);
    stream_chain(streamed_outputs[1], comp::Precision::Float32, false);
    stream_chain(streamed_outputs[2], comp::Precision::Float64, false);
    // The command, by default and with --float64.
    std::vector<std::string> command_outputs{"command.png", "command64.png"};
    for (const std::string& out : command_outputs) {
        std::vector<std::string> args{"-e", "L0 over L1 over L2 over L3 over L4 over L5 over L6 over L7", "-o", file(out)};
        if (out == "command64.png") args.insert(args.begin(), "--float64");
        for (int k = 0; k < 8; ++k) args.push_back("L" + std::to_string(k) + "=" + file("L" + std::to_string(k) + ".png"));
        const comp::test::CommandResult cmd = comp::test::run_comp(args, folder.path());
        ASSERT_EQ(cmd.status, 0) << cmd.err;
    }
    // The float32 result written whole: no exact values to recompute from.
    {
        std::vector<Image> layers;
        for (int k = 0; k < 8; ++k) layers.push_back(comp::read(file("L" + std::to_string(k) + ".png")));
        Image whole = layers[7];
        for (int k = 6; k >= 0; --k) whole = comp::over(layers[std::size_t(k)], whole);
        comp::write(whole, file("whole.png"));
    }
    auto wrong_bytes = [&](const std::string& name) {
        const std::vector<unsigned char> got = read_oiio_bytes(file(name));
        EXPECT_EQ(got.size(), std::size_t(n) * 4) << name;
        int wrong = 0;
        for (int i = 0; i < n && got.size() == std::size_t(n) * 4; ++i) {
            const std::array<int, 4> want = reference_bytes(near_tie_stacks[i]);
            for (int c = 0; c < 4; ++c) wrong += got[std::size_t(i) * 4 + std::size_t(c)] != want[std::size_t(c)];
        }
        return wrong;
    };
    for (const std::string& name : streamed_outputs) EXPECT_EQ(wrong_bytes(name), 0) << name << ", of " << n * 4 << " bytes";
    for (const std::string& name : command_outputs) EXPECT_EQ(wrong_bytes(name), 0) << name << ", of " << n * 4 << " bytes";
    EXPECT_GT(wrong_bytes("whole.png"), 0) << "these pixels are where the float32 result misses";
}

bool oiio_module_loaded() {
    std::ifstream maps("/proc/self/maps");
    std::string text((std::istreambuf_iterator<char>(maps)), {});
    return text.find("libcomp_oiio") != std::string::npos;
}

TEST_F(CodecTest, APngJobNeverLoadsTheOpenImageIOModule) {
    // CTest runs each case in a process of its own; run with the others, one may have loaded it.
    if (oiio_module_loaded()) GTEST_SKIP() << "an earlier test in this process loaded the module";
    std::mt19937 rng(5);
    comp::write(comp::test::random_image(rng, Box{0, 0, 32, 32}, Box{0, 0, 32, 32}), file("a.png"));
    auto src = comp::open_band_source(file("a.png"));
    Image band(src->display(), src->data());
    src->read(band);
    comp::write(comp::read(file("a.png")), file("b.jpg"));
    comp::read(file("b.jpg"));
    EXPECT_FALSE(oiio_module_loaded());
}

}  // namespace

// Deep images (comp/deep.h): storage, deep EXR files both ways with OpenImageIO's deep API,
// and tidy, merge, holdout, flatten, deepen on the hard cases docs/numerical-policy.md names.
#include <gtest/gtest.h>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "support/files.h"

namespace {

using comp::Box;
using comp::DeepImage;
using comp::DeepSample;
using comp::test::TempDir;
using Pixels = std::vector<std::vector<DeepSample>>;

constexpr float inf = std::numeric_limits<float>::infinity();

DeepImage make_deep(const Box& data, const Pixels& pixels, const Box& display = {}) {
    std::vector<std::uint32_t> counts;
    for (const auto& p : pixels) counts.push_back(std::uint32_t(p.size()));
    DeepImage d(display.empty() ? data : display, data, counts);
    for (std::size_t i = 0; i < pixels.size(); ++i) std::copy(pixels[i].begin(), pixels[i].end(), d.samples(i));
    return d;
}

DeepImage one_pixel(const std::vector<DeepSample>& s) { return make_deep(Box{0, 0, 1, 1}, {s}); }

DeepSample point(float c, float a, float z) { return {c * a, c * a, c * a, a, z, z}; }
DeepSample volume(float c, float a, float z, float zback) { return {c * a, c * a, c * a, a, z, zback}; }

std::vector<DeepSample> samples_of(const DeepImage& d, std::size_t i) {
    return std::vector<DeepSample>(d.samples(i), d.samples(i) + d.count(i));
}

// Random deep pixels: 0 to 5 samples, points and volumes, in random order, some overlapping.
DeepImage random_deep(std::mt19937& rng, const Box& data, bool volumes = true, const Box& display = {}) {
    std::uniform_int_distribution<int> n(0, 5);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    Pixels pixels(std::size_t(data.area()));
    for (auto& p : pixels) {
        for (int k = n(rng); k > 0; --k) {
            float a = u(rng), z = 1 + 9 * u(rng);
            float zb = volumes && u(rng) < 0.5f ? z + 2 * u(rng) : z;
            p.push_back({u(rng) * a, u(rng) * a, u(rng) * a, a, z, zb});
        }
    }
    return make_deep(data, pixels, display);
}

bool same(const DeepImage& a, const DeepImage& b) {
    if (!(a.data() == b.data()) || !(a.display() == b.display()) || a.offsets() != b.offsets()) return false;
    for (std::size_t i = 0; i < a.all_samples().size(); ++i) {
        const DeepSample &p = a.all_samples()[i], &q = b.all_samples()[i];
        if (std::memcmp(&p, &q, sizeof p) != 0) return false;
    }
    return true;
}

// --- storage -------------------------------------------------------------------------

TEST(Deep, CountsBecomeOffsetsByPrefixSum) {
    DeepImage d(Box{0, 0, 2, 2}, Box{0, 0, 2, 2}, {3, 0, 2, 1});
    EXPECT_EQ(d.sample_count(), 6u);
    EXPECT_EQ(d.offset(0), 0u);
    EXPECT_EQ(d.offset(1), 3u);
    EXPECT_EQ(d.offset(2), 3u);
    EXPECT_EQ(d.offset(3), 5u);
    EXPECT_EQ(d.count(2), 2u);
    EXPECT_EQ(d.index(1, 1), 3u);
}

TEST(Deep, SampleArrayIsHeldToTheMemoryBudget) {
    comp::set_memory_budget(1 << 20);
    EXPECT_THROW(DeepImage(Box{0, 0, 1, 1}, Box{0, 0, 1, 1}, {100000}), comp::LimitError);
    comp::set_memory_budget(0);
    EXPECT_THROW(DeepImage(Box{0, 0, 2, 2}, Box{0, 0, 2, 2}, {1, 2}), comp::Error);
}

// --- tidy and its hard cases ---------------------------------------------------------

TEST(DeepTidy, SortsSamplesGivenInReverseOrder) {
    DeepImage t = comp::tidy(one_pixel({point(1, .5f, 3), point(1, .5f, 2), point(1, .5f, 1)}));
    auto s = samples_of(t, 0);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[0].z, 1);
    EXPECT_EQ(s[1].z, 2);
    EXPECT_EQ(s[2].z, 3);
}

TEST(DeepTidy, SplitsOverlappingVolumesSoNoneOverlap) {
    DeepImage t = comp::tidy(one_pixel({volume(1, .5f, 1, 3), volume(.5f, .5f, 2, 4)}));
    auto s = samples_of(t, 0);
    ASSERT_EQ(s.size(), 3u);  // [1,2], [2,3] (both merged), [3,4]
    for (std::size_t i = 0; i + 1 < s.size(); ++i) EXPECT_LE(s[i].zback, s[i + 1].z);
    // Half of a volume of alpha 0.5: 1 - sqrt(0.5).
    EXPECT_NEAR(s[0].a, 1 - std::sqrt(0.5), 1e-7);
    // The whole pixel still flattens to the same picture (Beer-Lambert is exact under splitting).
    comp::Image f0 = comp::flatten(one_pixel({volume(1, .5f, 1, 3), volume(.5f, .5f, 2, 4)}));
    comp::Image f1 = comp::flatten(t);
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(f0.pixel(0, 0)[k], f1.pixel(0, 0)[k], 1e-6);
}

TEST(DeepTidy, SplittingAnOpaqueVolumeKeepsEveryPieceOpaque) {
    // The textbook formula divides by log(1 - alpha) = -inf.
    DeepImage t = comp::tidy(one_pixel({volume(.8f, 1, 1, 3), point(1, .5f, 2)}));
    auto s = samples_of(t, 0);
    ASSERT_EQ(s.size(), 3u);
    for (const auto& x : s) {
        EXPECT_TRUE(std::isfinite(x.r) && std::isfinite(x.a));
    }
    EXPECT_EQ(s[0].a, 1);
    EXPECT_FLOAT_EQ(s[0].r, .8f);
    comp::Image f = comp::flatten(t);
    EXPECT_FLOAT_EQ(f.pixel(0, 0)[0], .8f);  // the front piece hides the rest
    EXPECT_EQ(f.pixel(0, 0)[3], 1);
}

TEST(DeepTidy, SplittingAlphaWithin1e7Of1KeepsItsDigits) {
    const float a = 1 - 1e-7f;  // 0.99999988
    DeepImage d = one_pixel({volume(1, a, 1, 3), point(0, 0, 2)});
    auto s = samples_of(comp::tidy(d), 0);
    ASSERT_EQ(s.size(), 3u);
    // Each half: 1 - sqrt(1 - a), i.e. transmission sqrt(1.19e-7) = 3.45e-4.
    EXPECT_NEAR(1 - double(s[0].a), std::sqrt(1 - double(a)), 1e-7);
    comp::Image f = comp::flatten(d);
    EXPECT_NEAR(f.pixel(0, 0)[3], a, 1e-7);
    EXPECT_NEAR(f.pixel(0, 0)[0], a, 1e-7);
}

TEST(DeepTidy, AlphaZeroVolumeSplitsItsColourByThickness) {
    DeepImage t = comp::tidy(one_pixel({{.4f, .4f, .4f, 0, 1, 5}, point(0, 0, 2)}));
    auto s = samples_of(t, 0);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_FLOAT_EQ(s[0].r, .1f);  // [1,2] is a quarter of [1,5]
    EXPECT_FLOAT_EQ(s[2].r, .3f);
    EXPECT_EQ(s[0].a, 0);
    EXPECT_FLOAT_EQ(comp::flatten(t).pixel(0, 0)[0], .4f);  // emission adds up
}

TEST(DeepTidy, ZeroThicknessSamplesAreNotSplitAndCoincidentOnesMerge) {
    DeepImage t = comp::tidy(one_pixel({point(1, .5f, 2), point(.2f, .5f, 2)}));
    auto s = samples_of(t, 0);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_FLOAT_EQ(s[0].a, .75f);  // 1 - (1-.5)(1-.5)
    EXPECT_FLOAT_EQ(s[0].r, .75f * .6f);  // equal absorbance: the mean colour
    EXPECT_EQ(s[0].z, 2);
    EXPECT_EQ(s[0].zback, 2);
}

TEST(DeepTidy, CoincidentOpaqueSamplesShareEqually) {
    auto s = samples_of(comp::tidy(one_pixel({point(1, 1, 2), point(.5f, 1, 2), point(.3f, .5f, 2)})), 0);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].a, 1);
    EXPECT_FLOAT_EQ(s[0].r, .75f);
}

TEST(DeepTidy, NanDepthGoesBehindEverythingAndInfIsKept) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    auto s = samples_of(comp::tidy(one_pixel({point(1, .5f, nan), point(1, .5f, inf), point(1, .5f, 1)})), 0);
    ASSERT_EQ(s.size(), 1u + 1u);  // NaN becomes +inf and coincides with the +inf one
    EXPECT_EQ(s[0].z, 1);
    EXPECT_EQ(s[1].z, inf);
    EXPECT_FLOAT_EQ(s[1].a, .75f);
    // A back in front of its front is a point; a volume to infinity is not split.
    auto v = samples_of(comp::tidy(one_pixel({{.1f, .1f, .1f, .5f, 3, 1}, volume(1, .5f, 2, inf), point(1, .1f, 5)})), 0);
    ASSERT_EQ(v.size(), 3u);
    EXPECT_EQ(v[0].z, 2);
    EXPECT_EQ(v[0].zback, inf);
    EXPECT_EQ(v[1].z, 3);
    EXPECT_EQ(v[1].zback, 3);
    for (const auto& x : v) EXPECT_FALSE(std::isnan(x.r) || std::isnan(x.a));
}

TEST(DeepTidy, TenThousandSamplesInOnePixelFlattenWithin1e6OfFloat64) {
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<DeepSample> s;
    for (int i = 0; i < 10000; ++i) s.push_back(point(u(rng), .001f, 1 + 100 * u(rng)));
    std::vector<DeepSample> sorted = s;
    std::stable_sort(sorted.begin(), sorted.end(), [](auto& p, auto& q) { return p.z < q.z; });
    double c = 0, a = 0;
    for (std::size_t i = 0; i < sorted.size();) {  // coincident depths merge; none here in practice
        c += (1 - a) * sorted[i].r;
        a += (1 - a) * sorted[i].a;
        ++i;
    }
    comp::Image f = comp::flatten(one_pixel(s));
    EXPECT_NEAR(f.pixel(0, 0)[0], c, 1e-6);
    EXPECT_NEAR(f.pixel(0, 0)[3], a, 1e-6);
}

TEST(DeepTidy, TidyIsIdempotent) {
    std::mt19937 rng(3);
    DeepImage t = comp::tidy(random_deep(rng, Box{0, 0, 16, 8}));
    DeepImage tt = comp::tidy(t);
    ASSERT_EQ(t.offsets(), tt.offsets());
    for (std::size_t i = 0; i < t.all_samples().size(); ++i) {
        EXPECT_NEAR(t.all_samples()[i].a, tt.all_samples()[i].a, 1e-6);
        EXPECT_EQ(t.all_samples()[i].z, tt.all_samples()[i].z);
    }
}

// --- merge, holdout, flatten, deepen --------------------------------------------------

TEST(DeepMerge, OfPointSamplesFlattensToTheOverOfTheSortedSamples) {
    DeepImage a = one_pixel({point(1, .5f, 3)}), b = one_pixel({point(.5f, .25f, 1), point(.2f, .9f, 5)});
    comp::Image f = comp::flatten(comp::deep_merge(a, b));
    // front to back: b(1), a(3), b(5)
    double c = 0, al = 0;
    for (auto s : {point(.5f, .25f, 1), point(1, .5f, 3), point(.2f, .9f, 5)}) {
        c += (1 - al) * s.r;
        al += (1 - al) * s.a;
    }
    EXPECT_NEAR(f.pixel(0, 0)[0], c, 1e-7);
    EXPECT_NEAR(f.pixel(0, 0)[3], al, 1e-7);
    EXPECT_EQ(f.depth_at(0, 0), 1);
}

TEST(DeepMerge, IsSymmetricAndCoincidentSamplesFromTwoImagesMerge) {
    std::mt19937 rng(5);
    const Box frame{0, 0, 20, 10};
    DeepImage a = random_deep(rng, Box{0, 0, 12, 10}, true, frame), b = random_deep(rng, Box{4, 2, 20, 10}, true, frame);
    // Coincident samples from both images at one pixel.
    DeepImage p = one_pixel({point(1, .5f, 2)}), q = one_pixel({point(0, .5f, 2)});
    auto m = samples_of(comp::deep_merge(p, q), 0);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_FLOAT_EQ(m[0].a, .75f);
    EXPECT_FLOAT_EQ(m[0].r, .375f);
    DeepImage ab = comp::deep_merge(a, b), ba = comp::deep_merge(b, a);
    EXPECT_EQ(ab.data(), (Box{0, 0, 20, 10}));
    ASSERT_EQ(ab.offsets(), ba.offsets());
    for (std::size_t i = 0; i < ab.all_samples().size(); ++i) {
        EXPECT_NEAR(ab.all_samples()[i].r, ba.all_samples()[i].r, 1e-6);
        EXPECT_NEAR(ab.all_samples()[i].a, ba.all_samples()[i].a, 1e-6);
    }
}

TEST(DeepMerge, DisplayWindowsMustAgree) {
    DeepImage a = make_deep(Box{0, 0, 1, 1}, {{}}, Box{0, 0, 4, 4}), b = make_deep(Box{0, 0, 1, 1}, {{}}, Box{0, 0, 8, 8});
    EXPECT_THROW(comp::deep_merge(a, b), comp::Error);
}

TEST(DeepHoldout, AttenuatesByWhatLiesInFront) {
    DeepImage a = one_pixel({point(1, 1, 2), point(1, .5f, 6)});
    DeepImage b = one_pixel({point(0, .5f, 1), point(0, .5f, 4)});
    auto h = samples_of(comp::deep_holdout(a, b), 0);
    ASSERT_EQ(h.size(), 2u);
    EXPECT_FLOAT_EQ(h[0].a, .5f);  // behind one of B's halves
    EXPECT_EQ(h[0].z, 2);
    // Flattened: only the first sample shows, at half strength; the second is behind A's
    // own opaque sample (attenuating each sample by B alone would let it leak through).
    comp::Image f = comp::flatten(comp::deep_holdout(a, b));
    EXPECT_FLOAT_EQ(f.pixel(0, 0)[0], .5f);
    EXPECT_FLOAT_EQ(f.pixel(0, 0)[3], .5f);
    // B behind A leaves A as it was.
    comp::Image g = comp::flatten(comp::deep_holdout(one_pixel({point(1, .5f, 2)}), one_pixel({point(0, 1, 3)})));
    EXPECT_FLOAT_EQ(g.pixel(0, 0)[3], .5f);
}

TEST(DeepHoldout, TheTwoHoldoutsAddUpToTheMerge) {
    std::mt19937 rng(9);
    const Box box{0, 0, 16, 12};
    DeepImage a = random_deep(rng, box), b = random_deep(rng, box);
    comp::Image m = comp::flatten(comp::deep_merge(a, b));
    comp::Image ha = comp::flatten(comp::deep_holdout(a, b)), hb = comp::flatten(comp::deep_holdout(b, a));
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 16; ++x)
            for (int k = 0; k < 4; ++k)
                EXPECT_NEAR(ha.pixel(x, y)[k] + hb.pixel(x, y)[k], m.pixel(x, y)[k], 2e-6) << x << "," << y;
}

TEST(DeepFlatten, OfDeepenIsTheImageWithItsDepth) {
    comp::Image x(Box{0, 0, 4, 2}, Box{0, 0, 4, 2}, comp::Init::Zero, true);
    x.set(1, 0, {.25f, .5f, .125f, .5f});
    x.depth_row(0)[1] = 7;
    x.set(2, 1, {.1f, 0, 0, 0});  // glow: colour without alpha is kept
    x.depth_row(1)[2] = 3;
    DeepImage d = comp::deepen(x);
    EXPECT_EQ(d.sample_count(), 2u);
    comp::Image f = comp::flatten(d);
    for (int y = 0; y < 2; ++y)
        for (int xx = 0; xx < 4; ++xx)
            for (int k = 0; k < 4; ++k) EXPECT_EQ(f.pixel(xx, y)[k], x.pixel(xx, y)[k]);
    EXPECT_EQ(f.depth_at(1, 0), 7);
    EXPECT_EQ(f.depth_at(0, 0), inf);
    EXPECT_EQ(f.depth_at(2, 1), inf);  // no alpha: no depth
    comp::Image nodepth(2, 1);
    nodepth.set(0, 0, {1, 1, 1, 1});
    EXPECT_EQ(comp::deepen(nodepth, 4).samples(0)[0].z, 4);
}

// Pixels of point samples in depth order take flatten's fast path (no split, no sort); the
// same pixels with an empty volume far behind them take the general one. The two must agree
// bit for bit, for one operand and for a merge of two (and unsorted pixels still sort).
TEST(DeepFlatten, PointsInDepthOrderFlattenAsTheGeneralPathDoes) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    const Box data{0, 0, 64, 16};
    Pixels sorted_a, sorted_b, slow_a, reversed_a;
    for (int i = 0; i < data.area(); ++i) {
        for (Pixels* p : {&sorted_a, &sorted_b}) {
            std::vector<DeepSample> s;
            float z = 1;
            for (int k = int(u(rng) * 6); k > 0; --k) {
                z += 0.01f + u(rng);
                const float a = u(rng) < 0.2f ? 1.f : u(rng);
                s.push_back({u(rng) * a, u(rng) * a, u(rng) * a, a, z, z});
            }
            p->push_back(s);
        }
        slow_a.push_back(sorted_a.back());
        slow_a.back().push_back(volume(0, 0, 1e6f, 2e6f));  // alpha 0, no colour: changes nothing
        reversed_a.push_back(std::vector<DeepSample>(sorted_a.back().rbegin(), sorted_a.back().rend()));
    }
    const DeepImage a = make_deep(data, sorted_a), b = make_deep(data, sorted_b);
    const DeepImage slow = make_deep(data, slow_a), reversed = make_deep(data, reversed_a);
    auto same_pixels = [&](const comp::Image& x, const comp::Image& y) {
        for (int yy = 0; yy < data.y1; ++yy)
            for (int xx = 0; xx < data.x1; ++xx) {
                for (int k = 0; k < 4; ++k)
                    if (x.pixel(xx, yy)[k] != y.pixel(xx, yy)[k]) return false;
                if (x.depth_at(xx, yy) != y.depth_at(xx, yy)) return false;
            }
        return true;
    };
    EXPECT_TRUE(same_pixels(comp::flatten(a), comp::flatten(slow)));
    EXPECT_TRUE(same_pixels(comp::flatten(a), comp::flatten(reversed)));
    EXPECT_TRUE(same_pixels(comp::flatten_merge(a, b), comp::flatten_merge(slow, b)));
    EXPECT_TRUE(same_pixels(comp::flatten_merge(a, b), comp::flatten_merge(b, reversed)));
}

// --- files ---------------------------------------------------------------------------

TEST(DeepExr, RoundTripsEveryCompressionInFloatAndHalf) {
    std::mt19937 rng(1);
    TempDir dir("comp-deep");
    DeepImage d = random_deep(rng, Box{3, 2, 40, 150});
    d = DeepImage(Box{0, 0, 50, 160}, d.data(), d.offsets(), d.all_samples());
    for (const char* c : {"none", "rle", "zips"}) {
        const std::string f = dir.file(std::string(c) + ".exr");
        comp::write_deep(d, f, "float", c);
        EXPECT_TRUE(comp::is_deep_exr(f));
        EXPECT_TRUE(same(comp::read_deep(f), d)) << c;
        comp::write_deep(d, f, "half", c);
        DeepImage h = comp::read_deep(f);
        ASSERT_EQ(h.offsets(), d.offsets()) << c;
        for (std::size_t i = 0; i < d.all_samples().size(); ++i) {
            EXPECT_NEAR(h.all_samples()[i].r, d.all_samples()[i].r, 1e-3);
            EXPECT_EQ(h.all_samples()[i].z, d.all_samples()[i].z);  // depth stays float
        }
    }
    EXPECT_THROW(comp::write_deep(d, dir.file("x.exr"), "float", "piz"), comp::Error);
    EXPECT_THROW(comp::write_deep(d, dir.file("x.exr"), "float", "zip"), comp::Error);
    EXPECT_FALSE(std::filesystem::exists(dir.file("x.exr")));
    EXPECT_THROW(comp::write_deep(d, dir.file("x.exr"), "uint8", "zip"), comp::Error);
}

TEST(DeepExr, OpenImageIOReadsWhatCompWrites) {
    std::mt19937 rng(2);
    TempDir dir("comp-deep");
    DeepImage d = random_deep(rng, Box{0, 0, 30, 20});
    comp::write_deep(d, dir.file("d.exr"), "float", "zips");
    auto in = OIIO::ImageInput::open(dir.file("d.exr"));
    ASSERT_TRUE(in) << OIIO::geterror();
    ASSERT_TRUE(in->spec().deep);
    OIIO::DeepData dd;
    ASSERT_TRUE(in->read_native_deep_image(0, 0, dd)) << in->geterror();
    const auto& spec = in->spec();
    ASSERT_EQ(spec.nchannels, 6);
    std::vector<int> field(6);
    const char* names[6] = {"R", "G", "B", "A", "Z", "ZBack"};
    for (int c = 0; c < 6; ++c) field[c] = spec.channelindex(names[c]);
    for (std::size_t p = 0; p < d.pixel_count(); ++p) {
        ASSERT_EQ(dd.samples(std::int64_t(p)), int(d.count(p)));
        for (std::uint32_t s = 0; s < d.count(p); ++s)
            for (int c = 0; c < 6; ++c)
                EXPECT_EQ(dd.deep_value(std::int64_t(p), field[c], int(s)), (&d.samples(p)[s].r)[c]);
    }
}

class DeepExrFromOiio : public testing::TestWithParam<bool> {};  // tiled?

TEST_P(DeepExrFromOiio, CompReadsWhatOpenImageIOWrites) {
    TempDir dir("comp-deep");
    const int w = 37, h = 21;
    OIIO::ImageSpec spec(w, h, 6, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"R", "G", "B", "A", "Z", "ZBack"};
    spec.deep = true;
    spec.x = 2;
    spec.y = 1;
    spec.attribute("compression", "zips");
    if (GetParam()) {
        spec.tile_width = 16;
        spec.tile_height = 8;
    }
    OIIO::DeepData dd;
    dd.init(spec);
    for (int p = 0; p < w * h; ++p) {
        dd.set_samples(p, p % 4);
        for (int s = 0; s < p % 4; ++s)
            for (int c = 0; c < 6; ++c) dd.set_deep_value(p, c, s, float(p * 10 + s) + c * .125f);
    }
    auto out = OIIO::ImageOutput::create(dir.file("o.exr"));
    ASSERT_TRUE(out && out->open(dir.file("o.exr"), spec)) << OIIO::geterror();
    ASSERT_TRUE(out->write_deep_image(dd)) << out->geterror();
    out->close();
    DeepImage d = comp::read_deep(dir.file("o.exr"));
    EXPECT_EQ(d.data(), (Box{2, 1, 2 + w, 1 + h}));
    for (int p = 0; p < w * h; ++p) {
        ASSERT_EQ(int(d.count(std::size_t(p))), p % 4);
        for (int s = 0; s < p % 4; ++s)
            for (int c = 0; c < 6; ++c) EXPECT_EQ((&d.samples(std::size_t(p))[s].r)[c], float(p * 10 + s) + c * .125f);
    }
}

INSTANTIATE_TEST_SUITE_P(ScanlineAndTiled, DeepExrFromOiio, testing::Bool());

TEST(DeepExr, ReaderServesBandsOfRowsAndMergeFlattenStreams) {
    std::mt19937 rng(4);
    TempDir dir("comp-deep");
    const Box frame{0, 0, 40, 150};
    DeepImage a = random_deep(rng, Box{0, 3, 40, 150}, true, frame), b = random_deep(rng, Box{5, 0, 30, 140}, true, frame);
    comp::write_deep(a, dir.file("a.exr"), "float", "zips");
    comp::write_deep(b, dir.file("b.exr"), "float", "rle");
    comp::DeepReader r(dir.file("a.exr"));
    DeepImage rows = r.read_rows(70, 90);
    EXPECT_EQ(rows.data(), (Box{0, 70, 40, 90}));
    for (int y = 70; y < 90; ++y)
        for (int x = 0; x < 40; ++x) {
            const std::size_t i = rows.index(x, y), j = a.index(x, y);
            ASSERT_EQ(rows.count(i), a.count(j));
            for (std::uint32_t k = 0; k < a.count(j); ++k) EXPECT_EQ(rows.samples(i)[k].z, a.samples(j)[k].z);
        }
    comp::merge_flatten_files({dir.file("a.exr"), dir.file("b.exr")}, dir.file("flat.exr"), {.data_type = "float"});
    comp::Image streamed = comp::read(dir.file("flat.exr"));
    comp::Image whole = comp::flatten_merge(a, b), two_steps = comp::flatten(comp::deep_merge(a, b));
    ASSERT_EQ(streamed.data(), whole.data());
    ASSERT_EQ(two_steps.data(), whole.data());
    for (int y = whole.data().y0; y < whole.data().y1; ++y)
        for (int x = whole.data().x0; x < whole.data().x1; ++x) {
            for (int k = 0; k < 4; ++k) {
                ASSERT_EQ(streamed.pixel(x, y)[k], whole.pixel(x, y)[k]) << x << "," << y;
                ASSERT_NEAR(two_steps.pixel(x, y)[k], whole.pixel(x, y)[k], 1e-6) << x << "," << y;
            }
            EXPECT_EQ(two_steps.depth_at(x, y), whole.depth_at(x, y));
        }
}

TEST(DeepExr, BadFilesSayWhatIsWrong) {
    TempDir dir("comp-deep");
    EXPECT_THROW(comp::read_deep(dir.file("missing.exr")), comp::IoError);
    comp::test::write_text(dir.file("text.exr"), "not an exr");
    EXPECT_THROW(comp::read_deep(dir.file("text.exr")), comp::IoError);
    EXPECT_FALSE(comp::is_deep_exr(dir.file("text.exr")));
    // A header that claims a 2^30-row data window in a small file is refused before
    // OpenEXR allocates its chunk table.
    {
        DeepImage one(Box{0, 0, 1, 1}, Box{0, 0, 1, 1}, {1});
        comp::write_deep(one, dir.file("one.exr"), "float", "none");
        std::string bytes = comp::test::slurp(dir.file("one.exr"));
        const std::string name = std::string("dataWindow") + '\0' + "box2i" + '\0';
        const auto at = bytes.find(name);
        ASSERT_NE(at, std::string::npos);
        const std::int32_t ymax = 1 << 30;
        std::memcpy(&bytes[at + name.size() + 4 + 12], &ymax, 4);  // size, then xmin ymin xmax ymax
        comp::test::write_text(dir.file("huge.exr"), bytes);
        try {
            comp::read_deep(dir.file("huge.exr"));
            ADD_FAILURE() << "read a header claiming 2^30 rows";
        } catch (const comp::IoError& e) {
            EXPECT_NE(std::string(e.what()).find("huge.exr"), std::string::npos) << e.what();
        }
    }
    // A deep file whose samples exceed the budget is refused before they are allocated.
    DeepImage big(Box{0, 0, 64, 64}, Box{0, 0, 64, 64}, std::vector<std::uint32_t>(64 * 64, 64));
    comp::write_deep(big, dir.file("big.exr"), "half", "zips");
    comp::set_memory_budget(4 << 20);
    try {
        comp::read_deep(dir.file("big.exr"));
        ADD_FAILURE() << "read a file past the budget";
    } catch (const comp::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("memory budget"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("big.exr"), std::string::npos) << e.what();
    }
    comp::set_memory_budget(0);
}

}  // namespace

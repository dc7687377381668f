// The operator table against Porter & Duff's formulas, on the hard cases, plus the
// algebraic identities and the extent rule.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "comp/composite.h"
#include "comp/graph.h"
#include "comp/ops.h"
#include "support/compare.h"
#include "support/images.h"

namespace {

using comp::BinaryOp;
using comp::Box;
using comp::Image;
using comp::Pixel;
using comp::test::Alpha;
using comp::test::max_abs_error;
using comp::test::random_image;
using comp::test::RandomPixels;
using comp::test::same_bits;
using comp::test::same_or_both_nan;

// The paper's formulas, written out by hand (not read from the table under test). Alpha
// in a factor is clamped to [0, 1]; a zero factor drops its term.
float cl(float a) { return a < 0.f ? 0.f : (a > 1.f ? 1.f : a); }

Pixel reference(BinaryOp op, const Pixel& A, const Pixel& B) {
    const float aA = cl(A[3]), aB = cl(B[3]);
    Pixel o{};
    for (int k = 0; k < 4; ++k) {
        const float a = A[k], b = B[k];
        switch (op) {
            case BinaryOp::Clear: o[k] = 0.f; break;
            case BinaryOp::Src: o[k] = a; break;
            case BinaryOp::Dst: o[k] = b; break;
            case BinaryOp::Over: o[k] = a + (1.f - aA) * b; break;
            case BinaryOp::DstOver: o[k] = (1.f - aB) * a + b; break;
            case BinaryOp::In: o[k] = aB * a; break;
            case BinaryOp::DstIn: o[k] = aA * b; break;
            case BinaryOp::Out: o[k] = (1.f - aB) * a; break;
            case BinaryOp::DstOut: o[k] = (1.f - aA) * b; break;
            case BinaryOp::Atop: o[k] = k == 3 && A[3] >= 0.f && A[3] <= 1.f ? B[3] : aB * a + (1.f - aA) * b; break;
            case BinaryOp::DstAtop: o[k] = k == 3 && B[3] >= 0.f && B[3] <= 1.f ? A[3] : (1.f - aB) * a + aA * b; break;
            case BinaryOp::Xor: o[k] = (1.f - aB) * a + (1.f - aA) * b; break;
            case BinaryOp::Plus: o[k] = a + b; break;
        }
    }
    return o;
}

// The hard cases: alpha 0, 1, 1e-30, a denormal, 0.5 and its neighbours, above 1 (after
// plus); colours 0, ordinary, above alpha (emissive), above 1 and below 0.
std::vector<Pixel> hard_pixels() {
    const float denorm = std::numeric_limits<float>::denorm_min() * 7;
    const std::vector<float> alphas{0.f, 1.f, 1e-30f, denorm, 0.5f, std::nextafter(0.5f, 0.f),
                                    std::nextafter(0.5f, 1.f), 0.999f, 1.5f};
    const std::vector<float> colours{0.f, 0.25f, 1.f, 2.5f, -0.5f, 1e-30f, denorm, 60000.f};
    std::vector<Pixel> px;
    for (float a : alphas)
        for (float c : colours) px.push_back({c, c * 0.5f, 0.1f * a, a});
    return px;
}

Image image_of(const std::vector<Pixel>& px, int w, int h, bool along_x) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.set(x, y, px[std::size_t(along_x ? x : y)]);
    return img;
}

TEST(Operators, EveryOperatorMatchesTheFormulaOnHardCases) {
    const auto px = hard_pixels();
    const int n = int(px.size());
    const Image A = image_of(px, n, n, true), B = image_of(px, n, n, false);
    for (const auto& row : comp::binary_ops()) {
        const Image O = comp::composite(row.op, A, B);
        if (row.op == BinaryOp::Clear) {
            EXPECT_TRUE(O.empty()) << "clear computes nothing";
            continue;
        }
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                const Pixel got = O.at(x, y), want = reference(row.op, A.at(x, y), B.at(x, y));
                for (int k = 0; k < 4; ++k)
                    ASSERT_TRUE(same_or_both_nan(got[k], want[k]))
                        << row.name << " at A=" << x << " B=" << y << " channel " << k << ": got " << got[k]
                        << " want " << want[k];
            }
    }
}

TEST(Operators, ResultsAreFiniteForFiniteInputs) {
    const auto px = hard_pixels();
    const int n = int(px.size());
    const Image A = image_of(px, n, n, true), B = image_of(px, n, n, false);
    for (const auto& row : comp::binary_ops()) {
        const Image O = comp::composite(row.op, A, B);
        for (std::size_t i = 0; i < O.pixel_count() * 4; ++i) ASSERT_TRUE(std::isfinite(O.pixels()[i])) << row.name;
    }
}

TEST(Operators, NanPropagatesOnlyWhereItsOperandContributes) {
    Image A(1, 1), B(1, 1);
    A.set(0, 0, {NAN, 0.f, 0.f, 0.5f});
    B.set(0, 0, {0.2f, 0.2f, 0.2f, 1.f});
    EXPECT_TRUE(std::isnan(comp::over(A, B).at(0, 0)[0]));
    // dst_out drops A's term (Fa = 0); A's alpha is finite, so the result is clean.
    EXPECT_FLOAT_EQ(comp::dst_out(A, B).at(0, 0)[0], 0.5f * 0.2f);
    EXPECT_FLOAT_EQ(comp::dst(A, B).at(0, 0)[0], 0.2f);
}

TEST(Operators, UnaryOperatorsFollowPorterDuff) {
    Image A(1, 1);
    A.set(0, 0, {0.4f, 0.2f, 0.1f, 0.5f});
    const Pixel d = comp::darken(A, 0.8f).at(0, 0);
    EXPECT_EQ(d, (Pixel{0.8f * 0.4f, 0.8f * 0.2f, 0.8f * 0.1f, 0.5f})) << "darken scales colour, keeps alpha";
    const Pixel s = comp::dissolve(A, 0.3f).at(0, 0);
    EXPECT_EQ(s, (Pixel{0.3f * 0.4f, 0.3f * 0.2f, 0.3f * 0.1f, 0.3f * 0.5f}));
    const Pixel w = comp::opaque(A, 0.25f).at(0, 0);
    EXPECT_EQ(w, (Pixel{0.4f, 0.2f, 0.1f, 0.25f * 0.5f})) << "opaque scales alpha, keeps colour";
}

TEST(Operators, TableLookupByNameAndKeyword) {
    EXPECT_EQ(comp::find_binary_op("under"), BinaryOp::DstOver);
    EXPECT_EQ(comp::find_binary_op("held-out-by"), BinaryOp::Out);
    EXPECT_EQ(comp::find_binary_op("dst_atop"), BinaryOp::DstAtop);
    EXPECT_FALSE(comp::find_binary_op("overr").has_value());
    EXPECT_EQ(comp::find_unary_op("dissolve"), comp::UnaryOp::Dissolve);
    for (int i = 0; i < comp::binary_op_count; ++i) EXPECT_EQ(int(comp::binary_ops()[std::size_t(i)].op), i);
}

// ---- identities ----

// The identities' images: alpha exactly 0 or 1 in about one pixel in ten each; emissive
// ones have red up to 1.3 times alpha.
const RandomPixels emissive{.alpha = Alpha::ZeroThenOne, .edge = 0.1f, .red_gain = 1.3f};
const RandomPixels plain{.alpha = Alpha::ZeroThenOne, .edge = 0.1f};

TEST(Identities, ClearIsTheIdentityOfOver) {
    std::mt19937 rng(1);
    const Box frame{0, 0, 40, 30};
    const Image A = random_image(rng, frame, {3, 4, 37, 25}, emissive);
    const Image none(frame, Box{});
    EXPECT_TRUE(same_bits(comp::over(A, none), A));
    EXPECT_TRUE(same_bits(comp::over(none, A), A));
    // The same without the simplifier: the tile loop's handling of an absent operand.
    comp::Graph g(comp::GraphOptions{false, false});
    EXPECT_TRUE(same_bits(g.evaluate(g.binary(BinaryOp::Over, g.input(A), g.input(none))), A));
}

TEST(Identities, SwappedOperatorsAgreeBitForBit) {
    std::mt19937 rng(2);
    const Box frame{0, 0, 64, 48};
    const Image A = random_image(rng, frame, {0, 0, 50, 40}, emissive),
               B = random_image(rng, frame, {10, 5, 64, 48}, emissive);
    EXPECT_TRUE(same_bits(comp::over(A, B), comp::dst_over(B, A)));
    EXPECT_TRUE(same_bits(comp::in(A, B), comp::dst_in(B, A)));
    EXPECT_TRUE(same_bits(comp::out(A, B), comp::dst_out(B, A)));
    EXPECT_TRUE(same_bits(comp::atop(A, B), comp::dst_atop(B, A)));
    EXPECT_TRUE(same_bits(comp::xor_(A, B), comp::xor_(B, A)));
    EXPECT_TRUE(same_bits(comp::plus(A, B), comp::plus(B, A)));
}

TEST(Identities, OverIsAssociativeWithinAFewUlps) {
    std::mt19937 rng(3);
    const Box frame{0, 0, 128, 128};
    const Image A = random_image(rng, frame, frame, plain), B = random_image(rng, frame, frame, plain),
                C = random_image(rng, frame, frame, plain);
    const Image left = comp::over(comp::over(A, B), C), right = comp::over(A, comp::over(B, C));
    // Values lie in [0, 1]; measure the difference in units of float epsilon.
    const float worst = max_abs_error(left, right);
    const float ulps = worst / std::numeric_limits<float>::epsilon();
    RecordProperty("over_associativity_max_eps", std::to_string(ulps));
    EXPECT_LE(ulps, 3.f) << "max |(A over B) over C - A over (B over C)| = " << worst;
}

TEST(Identities, DissolveTransitionIsExactAtTheEnds) {
    std::mt19937 rng(4);
    const Box frame{0, 0, 32, 32};
    const Image A = random_image(rng, frame, {0, 0, 20, 32}, emissive),
               B = random_image(rng, frame, {8, 0, 32, 32}, emissive);
    auto transition = [&](float t) { return comp::plus(comp::dissolve(A, t), comp::dissolve(B, 1.f - t)); };
    EXPECT_TRUE(same_bits(transition(0.f), B));
    EXPECT_TRUE(same_bits(transition(1.f), A));
}

TEST(Identities, AtopNeverChangesTheBackgroundsAlpha) {
    std::mt19937 rng(5);
    const Box frame{0, 0, 64, 64};
    const Image A = random_image(rng, frame, {0, 0, 40, 64}, emissive),
               B = random_image(rng, frame, {20, 0, 64, 50}, emissive);
    const Image O = comp::atop(A, B);
    EXPECT_EQ(O.data(), B.data()) << "A atop B lives inside B";
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) ASSERT_EQ(O.at(x, y)[3], B.at(x, y)[3]) << x << "," << y;
}

TEST(Identities, PlusKeepsAlphaAboveOne) {
    Image A(1, 1);
    A.set(0, 0, {0.6f, 0.6f, 0.6f, 0.8f});
    const Pixel p = comp::plus(A, A).at(0, 0);
    EXPECT_FLOAT_EQ(p[3], 1.6f) << "alpha above one is kept in float";
    // Used as the front layer, its alpha is clamped inside the factor only: nothing behind shows.
    Image B(1, 1);
    B.set(0, 0, {1.f, 1.f, 1.f, 1.f});
    const Pixel o = comp::over(comp::plus(A, A), B).at(0, 0);
    EXPECT_FLOAT_EQ(o[0], 1.2f);
    EXPECT_FLOAT_EQ(o[3], 1.6f);
}

TEST(Identities, EmissivePixelsSurviveUnderPlus) {
    Image fire(1, 1), bg(1, 1);
    fire.set(0, 0, {0.7f, 0.3f, 0.f, 0.f});  // alpha 0, colour > 0: light with no coverage
    bg.set(0, 0, {0.1f, 0.1f, 0.1f, 1.f});
    const Pixel p = comp::plus(fire, bg).at(0, 0);
    EXPECT_FLOAT_EQ(p[0], 0.8f);
    EXPECT_FLOAT_EQ(p[3], 1.f);
    const Pixel q = comp::over(fire, bg).at(0, 0);
    EXPECT_FLOAT_EQ(q[0], 0.8f) << "over adds an emissive pixel's colour and hides nothing";
}

// ---- extents ----

Pixel brute_force(BinaryOp op, const Image& A, const Image& B, int x, int y) {
    return reference(op, A.at(x, y), B.at(x, y));
}

TEST(Extents, OffsetWindowsMatchBruteForceFullFrame) {
    std::mt19937 rng(6);
    const Box frame{0, 0, 90, 70};
    const Image A = random_image(rng, frame, {5, 10, 60, 50}, emissive),
               B = random_image(rng, frame, {30, 25, 88, 69}, emissive);
    for (const auto& row : comp::binary_ops()) {
        const Image O = comp::composite(row.op, A, B);
        EXPECT_EQ(O.display(), frame);
        EXPECT_TRUE(frame.contains(O.data()));
        for (int y = frame.y0; y < frame.y1; ++y)
            for (int x = frame.x0; x < frame.x1; ++x) {
                const Pixel got = O.at(x, y), want = brute_force(row.op, A, B, x, y);
                for (int k = 0; k < 4; ++k)
                    ASSERT_TRUE(same_or_both_nan(got[k], want[k])) << row.name << " at " << x << "," << y;
            }
    }
}

TEST(Extents, FollowTheFactors) {
    const Box a{0, 0, 10, 10}, b{5, 5, 20, 20};
    EXPECT_EQ(comp::extent(BinaryOp::In, a, b), (Box{5, 5, 10, 10})) << "in: intersection";
    EXPECT_EQ(comp::extent(BinaryOp::Over, a, b), (Box{0, 0, 20, 20})) << "over: union";
    EXPECT_TRUE(comp::extent(BinaryOp::Clear, a, b).empty()) << "clear: nothing";
    EXPECT_EQ(comp::extent(BinaryOp::Atop, a, b), b) << "atop: inside B";
    EXPECT_EQ(comp::extent(BinaryOp::Out, a, b), a) << "out: inside A";
    EXPECT_EQ(comp::extent(BinaryOp::DstIn, a, b), (Box{5, 5, 10, 10}));
    EXPECT_TRUE(comp::extent(BinaryOp::In, a, Box{50, 50, 60, 60}).empty());
}

TEST(Extents, MismatchedDisplayWindowsTakeBsFrame) {
    // Nuke's Merge rule (graph.h): the result has B's frame; its data follows the extent rule.
    const Image A(Box{0, 0, 10, 10}, Box{0, 0, 10, 10}), B(Box{0, 0, 20, 10}, Box{0, 0, 5, 5});
    const Image out = comp::over(A, B);
    EXPECT_EQ(out.display(), (Box{0, 0, 20, 10}));
    EXPECT_EQ(out.data(), (Box{0, 0, 10, 10}));
    EXPECT_EQ(comp::over(B, A).display(), (Box{0, 0, 10, 10}));
}

}  // namespace

// Layers of different sizes, placed where they belong: the frame rule for operands whose
// display windows differ, translate, crop, reformat (with and without scaling), in the Graph,
// the eager API, the language and the command.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/expr/script.h"
#include "comp/graph.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "comp/stream.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace expr = comp::expr;
using comp::BinaryOp;
using comp::Box;
using comp::Graph;
using comp::Image;
using comp::NodeId;
using comp::Pixel;
using comp::ResampleFilter;

namespace {

Image random_layer(unsigned seed, const Box& display, const Box& data) {
    std::mt19937 rng(seed);
    return comp::test::random_image(rng, display, data);
}

// The value of `a` at (x, y) bit for bit equal to `b` at (x - dx, y - dy), everywhere in box.
void expect_moved(const Image& a, const Image& b, int dx, int dy, const Box& box) {
    for (int y = box.y0; y < box.y1; ++y)
        for (int x = box.x0; x < box.x1; ++x) {
            const Pixel p = a.at(x, y), q = b.at(x - dx, y - dy);
            for (int c = 0; c < 4; ++c)
                ASSERT_TRUE(comp::test::same_bits(p[c], q[c])) << "at (" << x << ", " << y << ") channel " << c;
        }
}

using comp::test::CollectSink;

expr::Script compile(const std::string& text, std::vector<std::string> inputs = {"A", "B"}, bool frames = false) {
    expr::CompileOptions o;
    o.inputs = std::move(inputs);
    o.frames = frames;
    return expr::compile(text, "test.comp", o);
}

// "E209 1:14" for the first error: its code, line and column.
std::string first_error(const expr::Script& s) {
    for (const auto& d : s.diagnostics)
        if (d.severity == expr::Severity::Error) {
            return std::string(expr::info(d.code).id) + " " + std::to_string(d.line) + ":" + std::to_string(d.column) +
                   (d.note.empty() ? "" : " " + d.note);
        }
    return "none";
}

}  // namespace

// ---- The frame rule ----------------------------------------------------------------------

TEST(Frames, DifferentDisplayWindowsCompositeInBsFrameWithTheUnionOfTheData) {
    const Image logo = random_layer(1, Box{0, 0, 64, 64}, Box{0, 0, 64, 64});
    const Image plate = comp::test::solid_image(Box{0, 0, 192, 108}, Box{0, 0, 192, 108}, {0.2f, 0.3f, 0.4f, 1.f});
    const Image out = comp::over(logo, plate);
    EXPECT_EQ(out.display(), plate.display()) << "the result has B's frame, as Nuke's Merge";
    EXPECT_EQ(out.data(), plate.data());
    for (int y : {0, 10, 63, 64, 107})
        for (int x : {0, 31, 63, 64, 191}) {
            const Pixel a = logo.at(x, y), b = plate.at(x, y), o = out.at(x, y);
            for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(o[c], a[c] + (1 - std::min(1.f, a[3])) * b[c]);
        }
    // The other way round: the logo's frame, and the data of both (which an EXR keeps).
    const Image under = comp::over(plate, logo);
    EXPECT_EQ(under.display(), logo.display());
    EXPECT_EQ(under.data(), plate.data());
}

TEST(Frames, SimplificationKeepsTheFrameTheRuleGives) {
    const Image a = random_layer(2, Box{0, 0, 10, 10}, Box{0, 0, 4, 4});
    const Image b = random_layer(3, Box{0, 0, 30, 20}, Box{6, 6, 9, 9});
    Graph g;
    const NodeId na = g.input(a, "A"), nb = g.input(b, "B");
    const NodeId nothing = g.binary(BinaryOp::In, na, nb);  // disjoint: clear, in B's frame
    EXPECT_TRUE(g.is_clear(nothing));
    EXPECT_EQ(g.display(nothing), b.display());
    const NodeId same = g.binary(BinaryOp::Over, na, nothing);  // A's pixels, in the clear's frame
    EXPECT_EQ(g.extent(same), a.data());
    EXPECT_EQ(g.display(same), b.display());
    EXPECT_EQ(g.evaluate(same).display(), b.display());
    EXPECT_EQ(g.display(g.unary(comp::UnaryOp::Darken, na, 0.5f)), a.display());
}

// ---- translate, crop, reframe -------------------------------------------------------------

TEST(Placement, TranslateMovesTheDataAndKeepsTheFrame) {
    const Image a = random_layer(4, Box{0, 0, 40, 30}, Box{2, 3, 20, 17});
    Graph g;
    const NodeId t = g.translate(g.input(a, "A"), 7, -5);
    EXPECT_EQ(g.extent(t), (Box{9, -2, 27, 12}));
    EXPECT_EQ(g.display(t), a.display());
    const Image out = g.evaluate(t);
    EXPECT_EQ(out.data(), (Box{9, -2, 27, 12}));
    expect_moved(out, a, 7, -5, Box{0, -5, 40, 30});
    EXPECT_NE(g.describe(t).find("moved by (7, -5)"), std::string::npos) << g.describe(t);
}

TEST(Placement, TranslatingACompositeIsCompositingTheTranslatedLayers) {
    const Image a = random_layer(5, Box{0, 0, 32, 32}, Box{0, 0, 20, 12});
    const Image b = random_layer(6, Box{0, 0, 32, 32}, Box{8, 4, 30, 30});
    Graph g;
    const NodeId na = g.input(a, "A"), nb = g.input(b, "B");
    const NodeId moved = g.translate(g.binary(BinaryOp::Atop, g.unary(comp::UnaryOp::Darken, na, 0.5f), nb), -3, 9);
    const Image eager = comp::translate(comp::atop(comp::darken(a, 0.5f), b), -3, 9);
    const Image fused = g.evaluate(moved);
    EXPECT_EQ(fused.data(), eager.data());
    expect_moved(fused, eager, 0, 0, fused.data());
    // The moved DAG reads each input in place, at its offset: no step copies a layer.
    EXPECT_EQ(g.describe_program(moved, fused.data()).find("resample"), std::string::npos);
}

TEST(Placement, CropKeepsThePixelsInsideTheBoxAndTheFrame) {
    const Image a = random_layer(7, Box{0, 0, 40, 30}, Box{0, 0, 40, 30});
    const Image b = random_layer(8, Box{0, 0, 40, 30}, Box{10, 5, 35, 25});
    const Box box{5, 8, 22, 40};
    Graph g;
    const NodeId c = g.crop(g.binary(BinaryOp::Xor, g.input(a, "A"), g.input(b, "B")), box);
    EXPECT_EQ(g.extent(c), (Box{5, 8, 22, 30}));
    EXPECT_EQ(g.display(c), a.display());
    const Image out = g.evaluate(c), whole = comp::xor_(a, b);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
            const Pixel expect = box.contains(x, y) ? whole.at(x, y) : Pixel{0, 0, 0, 0};
            ASSERT_EQ(out.at(x, y), expect) << x << ", " << y;
        }
    EXPECT_TRUE(g.is_clear(g.crop(g.input(a, "A"), Box{100, 100, 110, 110})));
    EXPECT_THROW(g.crop(g.input(a, "A"), Box{10, 0, 5, 5}), comp::Error);
}

TEST(Placement, ReframeSetsTheFrameAndMovesNoPixel) {
    const Image a = random_layer(9, Box{0, 0, 40, 30}, Box{3, 3, 50, 20});
    const Image out = comp::reframe(a, Box{0, 0, 20, 10});
    EXPECT_EQ(out.display(), (Box{0, 0, 20, 10}));
    EXPECT_EQ(out.data(), a.data());
    expect_moved(out, a, 0, 0, a.data());
}

TEST(Placement, TranslatesPastThe32BitRangeAreRefusedNotWrapped) {
    const Image a = random_layer(10, Box{0, 0, 8, 8}, Box{0, 0, 8, 8});
    Graph g;
    const NodeId na = g.input(a, "A");
    try {
        g.translate(na, 2147483647, 0);
        FAIL() << "expected comp::Error";
    } catch (const comp::Error& e) {
        EXPECT_NE(std::string(e.what()).find("32-bit range"), std::string::npos) << e.what();
    }
    // Far apart but within range: a box, refused by the output limit before any band is read.
    const NodeId far = g.binary(BinaryOp::Over, g.translate(na, 1 << 29, 1 << 29), g.translate(na, -(1 << 29), 0));
    EXPECT_EQ(g.extent(far).width(), (1 << 30) + 8);
    CollectSink sink(a.display(), Box{});
    EXPECT_THROW(comp::stream(g, far, {}, sink), comp::LimitError);
}

TEST(Placement, StreamingReadsEachBandAtItsOffsetAndMatchesEvaluate) {
    const Image a = random_layer(11, Box{0, 0, 64, 200}, Box{0, 0, 64, 200});
    const Image plate = random_layer(12, Box{0, 0, 96, 160}, Box{0, 0, 96, 160});
    comp::ImageSource sa(a), sp(plate);
    Image band_a(a.display(), Box{}), band_p(plate.display(), Box{});
    Graph g;
    const NodeId na = g.input_band(band_a, a.data(), "A"), np = g.input_band(band_p, plate.data(), "P");
    // The same input at two vertical offsets, and a crop: the band holds the rows of both.
    const NodeId root = g.binary(BinaryOp::Over, g.translate(na, 10, -37),
                                 g.binary(BinaryOp::Over, g.crop(g.translate(na, 50, 90), Box{0, 0, 80, 150}), np));
    CollectSink sink(g.display(root), g.extent(root));
    comp::stream(g, root, {{&sa, &band_a}, {&sp, &band_p}}, sink, {}, 16);

    Graph whole;
    const NodeId wa = whole.input(a, "A"), wp = whole.input(plate, "P");
    const NodeId wroot = whole.binary(
        BinaryOp::Over, whole.translate(wa, 10, -37),
        whole.binary(BinaryOp::Over, whole.crop(whole.translate(wa, 50, 90), Box{0, 0, 80, 150}), wp));
    const Image expect = whole.evaluate(wroot);
    EXPECT_EQ(sink.image.data(), expect.data());
    expect_moved(sink.image, expect, 0, 0, expect.data());
}

// ---- resampling --------------------------------------------------------------------------

namespace {

double lanczos3(double x) {
    auto sinc = [](double v) { return v == 0 ? 1.0 : std::sin(M_PI * v) / (M_PI * v); };
    return std::abs(x) < 3 ? sinc(x) * sinc(x / 3) : 0;
}

// How a reference treats taps past the source data's edge.
enum class Edge {
    Exclude,  // comp's rule (docs/language.md): left out, the rest normalized
    Clamp,    // OpenImageIO's (its resize reads through ImageBuf::WrapClamp and normalizes
              // over every tap): a tap past the edge reads the nearest edge pixel
};

// The resampled value at destination pixel (x, y), straight from the definition: the 2-D
// tensor filter over every source pixel it reaches, normalized.
Pixel reference_resample(const Image& src, int w, int h, int x, int y, Edge edge = Edge::Exclude) {
    const Box f = src.display(), d = src.data();
    const double sx = double(w) / f.width(), sy = double(h) / f.height();
    const double stx = std::max(1.0, 1 / sx), sty = std::max(1.0, 1 / sy);
    const double u = f.x0 + (x + 0.5) / sx, v = f.y0 + (y + 0.5) / sy;
    const Box reach{int(std::floor(u - 3 * stx)) - 1, int(std::floor(v - 3 * sty)) - 1,
                    int(std::ceil(u + 3 * stx)) + 2, int(std::ceil(v + 3 * sty)) + 2};
    const Box taps = edge == Edge::Exclude ? intersect(reach, d) : reach;
    double acc[4] = {0, 0, 0, 0}, total = 0;
    for (int j = taps.y0; j < taps.y1; ++j)
        for (int i = taps.x0; i < taps.x1; ++i) {
            const double k = lanczos3((i + 0.5 - u) / stx) * lanczos3((j + 0.5 - v) / sty);
            if (k == 0) continue;
            total += k;
            const Pixel p = src.at(std::clamp(i, d.x0, d.x1 - 1), std::clamp(j, d.y0, d.y1 - 1));
            for (int c = 0; c < 4; ++c) acc[c] += k * p[c];
        }
    Pixel out{};
    for (int c = 0; c < 4; ++c) out[c] = float(total != 0 ? acc[c] / total : 0);
    return out;
}

}  // namespace

TEST(Resample, MatchesTheDirectTwoDimensionalFilterUpAndDown) {
    const Image src = random_layer(13, Box{0, 0, 40, 30}, Box{4, 2, 33, 27});
    for (auto [w, h] : {std::pair{17, 11}, std::pair{97, 64}, std::pair{40, 61}}) {
        const Image out = comp::resize(src, w, h, ResampleFilter::Lanczos3);
        EXPECT_EQ(out.display(), (Box{0, 0, w, h}));
        double worst = 0;
        for (int y = out.data().y0; y < out.data().y1; ++y)
            for (int x = out.data().x0; x < out.data().x1; ++x) {
                const Pixel got = out.at(x, y), want = reference_resample(src, w, h, x, y);
                for (int c = 0; c < 4; ++c) worst = std::max(worst, double(std::abs(got[c] - want[c])));
            }
        EXPECT_LT(worst, 2e-5) << w << "x" << h;
    }
}

TEST(Resample, AConstantPlateStaysConstantToItsEdgesAndTheDataIsTheScaledWindow) {
    const Image plate = comp::test::solid_image(Box{0, 0, 192, 108}, Box{0, 0, 192, 108}, {0.25f, 0.5f, 0.75f, 1.f});
    for (ResampleFilter f : {ResampleFilter::Lanczos3, ResampleFilter::Mitchell}) {
        const Image out = comp::resize(plate, 96, 54, f);
        EXPECT_EQ(out.data(), (Box{0, 0, 96, 54}));
        for (int y = 0; y < 54; ++y)
            for (int x = 0; x < 96; ++x) ASSERT_NEAR(out.at(x, y)[3], 1.f, 1e-6f) << x << ", " << y;
    }
    EXPECT_EQ(comp::resize(plate, 192, 108).data(), plate.data()) << "the identity";
}

TEST(Resample, IsMaterializedOnceAndReadAtEveryOffset) {
    const Image src = random_layer(14, Box{0, 0, 30, 20}, Box{0, 0, 30, 20});
    Graph g;
    const NodeId r = g.resample(g.input(src, "S"), 60, 40);
    const NodeId both = g.binary(BinaryOp::Plus, g.translate(r, 5, 3), g.crop(r, Box{0, 0, 30, 30}));
    const Image scaled = comp::resize(src, 60, 40);
    const Image out = g.evaluate(both);
    for (int y : {0, 5, 29, 39})
        for (int x : {0, 7, 31, 59}) {
            const Pixel a = scaled.at(x - 5, y - 3), b = Box{0, 0, 30, 30}.contains(x, y) ? scaled.at(x, y) : Pixel{};
            for (int c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(out.at(x, y)[c], a[c] + b[c]);
        }
    EXPECT_NE(g.describe(both).find("resample(%0, 60x40, lanczos3)"), std::string::npos) << g.describe(both);
}

TEST(Resample, OfABandInputSaysItNeedsTheWholeImage) {
    const Image src = random_layer(15, Box{0, 0, 30, 20}, Box{0, 0, 30, 20});
    Image band(src.display(), Box{});
    Graph g;
    const NodeId r = g.resample(g.input_band(band, src.data(), "Plate"), 15, 10);
    try {
        g.evaluate(r);
        FAIL() << "expected comp::Error";
    } catch (const comp::Error& e) {
        EXPECT_NE(std::string(e.what()).find("'Plate' is streamed"), std::string::npos) << e.what();
    }
}

// OpenImageIO's resize (oiiotool --resize:filter=lanczos3) as the reference, when oiiotool is
// installed (scripts/deps.sh openimageio-tools): away from the edges the two agree to float
// rounding (under 3e-5 on noise); within a filter's reach of the frame's edge they differ by up to
// 0.06 on noise. That difference is the edge rule alone: OpenImageIO repeats the edge pixel for
// taps past the edge, comp leaves those taps out and normalizes over the rest (docs/language.md),
// and oiiotool matches the same filter with the clamp-to-edge rule to float rounding everywhere.
TEST(Resample, AgreesWithOpenImageIOsResize) {
    if (std::system("command -v oiiotool >/dev/null 2>&1") != 0) GTEST_SKIP() << "oiiotool is not installed";
    comp::test::TempDir dir("comp_resample_oiio");
    const Image src = random_layer(16, Box{0, 0, 192, 108}, Box{0, 0, 192, 108});
    comp::WriteOptions exr;
    exr.data_type = "float";
    comp::write(src, dir.file("src.exr"), exr);
    for (auto [w, h] : {std::pair{96, 54}, std::pair{301, 170}}) {
        const std::string size = std::to_string(w) + "x" + std::to_string(h);
        ASSERT_EQ(comp::test::run("oiiotool " + dir.file("src.exr") + " --resize:filter=lanczos3 " + size +
                                      " -d float -o " + dir.file("ref.exr"),
                                  dir.path() / "oiiotool.log"),
                  0);
        const Image ref = comp::read(dir.file("ref.exr")), out = comp::resize(src, w, h);
        EXPECT_EQ(out.data(), ref.data()) << size;
        // The border: the pixels whose filter (3 source pixels each side) reaches the edge.
        const int border = int(std::ceil(3.0 * std::max(1.0, double(w) / 192))) + 1;
        double interior = 0, edge = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const bool inside = x >= border && y >= border && x < w - border && y < h - border;
                for (int c = 0; c < 4; ++c) {
                    double& worst = inside ? interior : edge;
                    worst = std::max(worst, double(std::abs(out.at(x, y)[c] - ref.at(x, y)[c])));
                }
            }
        double clamped = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const Pixel want = reference_resample(src, w, h, x, y, Edge::Clamp);
                for (int c = 0; c < 4; ++c) clamped = std::max(clamped, double(std::abs(ref.at(x, y)[c] - want[c])));
            }
        EXPECT_LT(interior, 1e-4) << size;
        EXPECT_LT(edge, 0.1) << size;
        EXPECT_LT(clamped, 1e-4) << size << ": the edge difference is OpenImageIO's clamp-to-edge rule";
        std::printf("lanczos3 %s vs oiiotool: max error %.2g inside, %.2g within %d pixels of the edge; "
                    "oiiotool vs the clamped-edge reference %.2g everywhere\n",
                    size.c_str(), interior, edge, border, clamped);
    }
}

// ---- the language ------------------------------------------------------------------------

TEST(PlacementLanguage, CallsAreCheckedWithLineAndColumn) {
    EXPECT_EQ(first_error(compile("X = A\ncrop(A, 0, 0, 10)")), "E205 2:1 write crop(X, x0, y0, x1, y1)");
    EXPECT_EQ(first_error(compile("translate(A, 1.5, 0) over B")), "E209 1:14");
    EXPECT_EQ(first_error(compile("reformat(A, 0, 10)")), "E209 1:13");
    EXPECT_EQ(first_error(compile("crop(A, 10, 0, 0, 10)")), "E209 1:1 the box is [x0, x1) x [y0, y1), y downward "
                                                             "from the top of the frame");
    EXPECT_EQ(first_error(compile("translate(A, B, 0)")).substr(0, 9), "E206 1:14");
    EXPECT_EQ(first_error(compile("reformat(A, 10, 10, filter=\"lanczos\")")), "E212 1:28 did you mean 'lanczos3'?");
    EXPECT_EQ(first_error(compile("reformat(A, 10, 10, resize=\"fit\")")), "E212 1:28 resize: scale none");
    EXPECT_EQ(first_error(compile("translate(A, 1, 2, filter=\"mitchell\")")).substr(0, 9), "E207 1:20");
    EXPECT_EQ(first_error(compile("t = frame * 0.5\ntranslate(A, t, 0)", {"A"}, true)), "none") << "per frame";
}

TEST(PlacementLanguage, UnknownCallsSuggestFunctionsFirst) {
    EXPECT_EQ(first_error(compile("crp(A, 0, 0, 1, 1)")), "E202 1:1 did you mean 'crop'?");
    EXPECT_EQ(first_error(compile("translat(A, 1, 1)")), "E202 1:1 did you mean 'translate'?");
    EXPECT_EQ(first_error(compile("reformt(A, 1, 1)")), "E202 1:1 did you mean 'reformat'?");
    EXPECT_EQ(first_error(compile("cropp(A, 1, 1)")), "E202 1:1 did you mean 'crop'?");
    EXPECT_EQ(first_error(compile("overr(A, B)")), "E202 1:1 did you mean 'over'?");
}

TEST(PlacementLanguage, PerFrameArgumentsAreRangeCheckedBeforeTheFirstFrame) {
    expr::Script s = compile("translate(A, frame / 2, 0)", {"A"}, true);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    const Image a = random_layer(17, Box{0, 0, 8, 8}, Box{0, 0, 8, 8});
    EXPECT_EQ(expr::evaluate(s, {{"A", &a}}, 4).data(), (Box{2, 0, 10, 8}));
    EXPECT_THROW(expr::evaluate(s, {{"A", &a}}, 3), expr::ScriptError);
}

TEST(PlacementLanguage, EvaluationMatchesTheEagerApi) {
    const Image a = random_layer(18, Box{0, 0, 50, 40}, Box{0, 0, 50, 40});
    const Image b = random_layer(19, Box{0, 0, 120, 90}, Box{0, 0, 120, 90});
    expr::Script s = compile("L = crop(translate(A, 40, 20), 45, 0, 200, 50)\nL over reformat(B, 100, 70, resize=\"none\")");
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    const Image got = expr::evaluate(s, {{"A", &a}, {"B", &b}});
    const Image want = comp::over(comp::crop(comp::translate(a, 40, 20), Box{45, 0, 200, 50}),
                                  comp::reframe(b, Box{0, 0, 100, 70}));
    EXPECT_EQ(got.display(), (Box{0, 0, 100, 70}));
    EXPECT_EQ(got.data(), want.data());
    expect_moved(got, want, 0, 0, want.data());
    expr::Script r = compile("reformat(B, 60, 45, filter=\"mitchell\")");
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    EXPECT_TRUE(r.scales());
    const Image scaled = expr::evaluate(r, {{"B", &b}}), eager = comp::resize(b, 60, 45, ResampleFilter::Mitchell);
    expect_moved(scaled, eager, 0, 0, eager.data());
}

// ---- the command, end to end --------------------------------------------------------------

class PlacementCli : public ::testing::Test {
  protected:
    comp::test::TempDir dir{"comp_placement_cli"};
    comp::test::CommandResult comp(const std::vector<std::string>& args) { return comp::test::run_comp(args, dir.path()); }
    void TearDown() override {
        if (HasFailure()) dir.keep();
    }
};

// The everyday composite: a 512x512 PNG logo with a transparent border, placed at (40, 20)
// over a 1920x1080 JPEG plate, streamed and with --save (evaluated whole): the same pixels,
// and those of the eager API on the same inputs.
TEST_F(PlacementCli, ALogoPlacedOverAPlateOfAnotherSize) {
    Image logo(512, 512);
    for (int y = 0; y < 512; ++y)
        for (int x = 0; x < 512; ++x)
            if (x >= 64 && x < 448 && y >= 64 && y < 448) logo.set(x, y, {0.9f, 0.1f * float(x % 8), 0.2f, 1.f});
    comp::write(logo, dir.file("logo.png"));
    Image plate(1920, 1080);
    for (int y = 0; y < 1080; ++y)
        for (int x = 0; x < 1920; ++x) plate.set(x, y, {float(x) / 1920.f, float(y) / 1080.f, 0.3f, 1.f});
    comp::write(plate, dir.file("plate.jpg"));

    auto r = comp({"-e", "translate(Logo, 40, 20) over Plate", "Logo=logo.png", "Plate=plate.jpg", "-o", "streamed.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    r = comp({"-e", "L = translate(Logo, 40, 20)\nL over Plate", "Logo=logo.png", "Plate=plate.jpg", "-o", "whole.png",
              "--save", "L=placed.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    const Image streamed = comp::read(dir.file("streamed.png")), whole = comp::read(dir.file("whole.png"));
    EXPECT_EQ(streamed.display(), (Box{0, 0, 1920, 1080}));
    EXPECT_EQ(streamed.data(), (Box{0, 0, 1920, 1080}));
    EXPECT_EQ(comp::test::max_abs_error(streamed, whole), 0.f);
    const Image placed = comp::read(dir.file("placed.exr"));
    EXPECT_EQ(placed.display(), (Box{0, 0, 512, 512})) << "translate keeps the frame";
    EXPECT_EQ(placed.data(), (Box{40, 20, 552, 532}));

    const Image in_logo = comp::read(dir.file("logo.png")), in_plate = comp::read(dir.file("plate.jpg"));
    comp::write(comp::over(comp::translate(in_logo, 40, 20), in_plate), dir.file("eager.png"));
    EXPECT_EQ(comp::test::max_abs_error(streamed, comp::read(dir.file("eager.png"))), 0.f);
    // Where the logo is opaque it replaces the plate; elsewhere the plate shows unchanged.
    EXPECT_EQ(streamed.at(40 + 100, 20 + 100), in_logo.at(100, 100));
    EXPECT_EQ(streamed.at(10, 10), in_plate.at(10, 10));
    EXPECT_EQ(streamed.at(1000, 700), in_plate.at(1000, 700));
}

TEST_F(PlacementCli, HelpListsThePlacementFunctions) {
    const auto r = comp({"--help"});
    for (const char* f : {"translate(X, dx, dy)", "crop(X, x0, y0, x1, y1)", "reformat(X, w, h)", "B's frame"})
        EXPECT_NE(r.out.find(f), std::string::npos) << f << " in:\n" << r.out;
}

TEST_F(PlacementCli, ReformatScalesAndAnExrKeepsDataOutsideTheFrame) {
    comp::write(comp::test::solid_image(Box{0, 0, 192, 108}, Box{0, 0, 192, 108}, {0.5f, 0.25f, 0.125f, 1.f}),
                dir.file("plate.exr"));
    comp::write(comp::test::solid_image(Box{0, 0, 32, 32}, Box{0, 0, 32, 32}, {1.f, 1.f, 1.f, 1.f}), dir.file("logo.exr"));
    auto r = comp({"-e", "reformat(Plate, 96, 54)", "Plate=plate.exr", "-o", "half.exr", "-v"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("resample(%0, 96x54, lanczos3)"), std::string::npos) << r.err;
    const Image half = comp::read(dir.file("half.exr"));
    EXPECT_EQ(half.display(), (Box{0, 0, 96, 54}));
    EXPECT_NEAR(half.at(0, 0)[0], 0.5f, 1e-3f);
    // A logo moved half out of the plate's frame: the EXR keeps the data outside it.
    r = comp({"-e", "translate(Logo, -16, 90) over Plate", "Logo=logo.exr", "Plate=plate.exr", "-o", "out.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    const Image out = comp::read(dir.file("out.exr"));
    EXPECT_EQ(out.display(), (Box{0, 0, 192, 108}));
    EXPECT_EQ(out.data(), (Box{-16, 0, 192, 122}));
    r = comp({"-e", "translate(Logo, 2147483647, 0) over Plate", "Logo=logo.exr", "Plate=plate.exr", "-o", "bad.exr"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("line 1, col 1"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("32-bit range"), std::string::npos) << r.err;
}

// Evaluation: a script's result equals chaining the eager composite.h calls, bit for bit,
// on random scripts over random images (offset data windows, alpha 0 and 1); --save values;
// load() relative to the script; per-frame numbers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/expr/script.h"
#include "comp/io.h"
#include "comp/raster/render.h"
#include "comp/stream.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace expr = comp::expr;
using comp::test::same_bits;
using comp::test::TempDir;

namespace {

std::string describe(const comp::Image& im) {
    return "display " + comp::to_string(im.display()) + " data " + comp::to_string(im.data());
}

// An image with an offset data window (often past the display's edges, sometimes empty),
// alpha 0 or 1 in half of its pixels.
comp::Image random_image(std::mt19937& rng, const comp::Box& display) {
    std::uniform_int_distribution<int> coord(-4, 12);
    comp::Box data{display.x0 + coord(rng), display.y0 + coord(rng), 0, 0};
    data.x1 = data.x0 + std::uniform_int_distribution<int>(0, display.width())(rng);
    data.y1 = data.y0 + std::uniform_int_distribution<int>(0, display.height())(rng);
    return comp::test::random_image(rng, display, data, {.alpha = comp::test::Alpha::Quarters});
}

// A random expression as script text and, alongside, its value computed eagerly.
struct Term {
    std::string text;
    comp::Image value;
};

struct Generator {
    std::mt19937& rng;
    std::vector<std::pair<std::string, const comp::Image*>> names;  // visible names

    int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }

    Term leaf() {
        auto& [name, image] = names[std::size_t(pick(int(names.size())))];
        return {name, *image};
    }

    // Parameter literals as a script writes them, with their value as the language folds it
    // (in double, rounded to float once).
    std::pair<std::string, float> parameter(bool may_exceed_one) {
        static const std::vector<std::pair<std::string, double>> common = {
            {"0", 0.0}, {"1", 1.0}, {".5", 0.5}, {"0.8", 0.8}, {"1 - 0.3", 1.0 - 0.3},
            {"(3 - 1) / 7", 2.0 / 7.0}, {"1e-3", 1e-3}, {"0.25 * 2", 0.5}};
        if (may_exceed_one && pick(4) == 0) return {"1.5", 1.5f};
        auto& [t, v] = common[std::size_t(pick(int(common.size())))];
        return {t, float(v)};
    }

    Term term(int depth) {
        if (depth == 0 || pick(4) == 0) return leaf();
        if (pick(4) == 0) {
            const auto& row = comp::unary_ops()[std::size_t(pick(comp::unary_op_count))];
            Term x = term(depth - 1);
            auto [p, v] = parameter(!row.scales_alpha);
            return {std::string(row.name) + "(" + x.text + ", " + p + ")", comp::apply(row.op, x.value, v)};
        }
        const auto& row = comp::binary_ops()[std::size_t(pick(comp::binary_op_count))];
        Term a = term(depth - 1), b = term(depth - 1);
        comp::Image v = comp::composite(row.op, a.value, b.value);
        if (!row.infix.empty() && pick(3) != 0)
            return {"(" + a.text + " " + std::string(row.infix) + " " + b.text + ")", std::move(v)};
        return {std::string(row.name) + "(" + a.text + ", " + b.text + ")", std::move(v)};
    }
};

}  // namespace

TEST(ExprEval, RandomScriptsEqualEagerChainsBitForBit) {
    std::mt19937 rng(20261213);
    for (int trial = 0; trial < 150; ++trial) {
        comp::Box display{std::uniform_int_distribution<int>(-3, 3)(rng), 0, 0, 0};
        display.x1 = display.x0 + std::uniform_int_distribution<int>(1, 40)(rng);
        display.y1 = display.y0 + std::uniform_int_distribution<int>(1, 12)(rng);
        std::vector<comp::Image> images;
        for (int i = 0; i < 4; ++i) images.push_back(random_image(rng, display));
        std::vector<std::string> input_names = {"A", "B", "C", "Layer_3"};
        expr::Inputs inputs;
        Generator gen{rng, {}};
        for (int i = 0; i < 4; ++i) {
            inputs[input_names[std::size_t(i)]] = &images[std::size_t(i)];
            gen.names.emplace_back(input_names[std::size_t(i)], &images[std::size_t(i)]);
        }
        // A few statements, each free to use the inputs and the statements before it.
        std::string script;
        std::vector<comp::Image> values;
        values.reserve(4);
        int statements = 1 + gen.pick(3);
        for (int s = 0; s < statements; ++s) {
            Term t = gen.term(1 + gen.pick(3));
            std::string name = "S" + std::to_string(s);
            script += name + " = " + t.text + (gen.pick(2) ? "\n" : "; ");
            values.push_back(std::move(t.value));
            gen.names.emplace_back(name, &values.back());
        }
        script += "S" + std::to_string(statements - 1) + "\n";
        expr::CompileOptions co;
        co.inputs = input_names;
        expr::Script s = expr::compile(script, "random.comp", co);
        // Unused inputs or statements are only warnings.
        ASSERT_TRUE(s.ok()) << script << s.format_diagnostics();
        comp::Image fused = expr::evaluate(s, inputs);
        ASSERT_TRUE(same_bits(fused, values.back()))
            << "trial " << trial << "\n" << script << "fused " << describe(fused) << ", eager " << describe(values.back());
    }
}

TEST(ExprEval, SavedIntermediatesEqualEagerAndTheResultStillMatches) {
    std::mt19937 rng(7);
    comp::Box display{0, 0, 31, 9};
    comp::Image a = random_image(rng, display), b = random_image(rng, display), c = random_image(rng, display);
    expr::CompileOptions co;
    co.inputs = {"A", "B", "C"};
    co.saves = {"X", "Y", "A"};
    expr::Script s = expr::compile("X = A over B\nY = darken(X, .5) in C\nZ = Y xor X\nZ", "t.comp", co);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::Evaluator ev(s);
    expr::Evaluation r = ev.run({{"A", &a}, {"B", &b}, {"C", &c}});
    comp::Image x = comp::over(a, b);
    comp::Image y = comp::in(comp::darken(x, 0.5f), c);
    EXPECT_TRUE(same_bits(r.saved.at("X"), x));
    EXPECT_TRUE(same_bits(r.saved.at("Y"), y));
    EXPECT_TRUE(same_bits(r.saved.at("A"), a));
    EXPECT_TRUE(same_bits(r.result, comp::xor_(y, x)));
    EXPECT_NE(r.description.find("xor"), std::string::npos) << r.description;
}

TEST(ExprEval, ANameUsedTwiceIsOneNode) {
    comp::Image a(8, 8), b(8, 8);
    a.set(1, 1, {0.5f, 0.f, 0.f, 0.5f});
    expr::CompileOptions co;
    co.inputs = {"A", "B"};
    expr::Script s = expr::compile("X = A over B\nX plus X", "t.comp", co);
    ASSERT_TRUE(s.ok());
    expr::Evaluator ev(s);
    expr::Evaluation r = ev.run({{"A", &a}, {"B", &b}});
    // The DAG lists the over once.
    std::string d = r.description;
    std::size_t first = d.find("over("), second = d.find("over(", first + 1);
    EXPECT_NE(first, std::string::npos) << d;
    EXPECT_EQ(second, std::string::npos) << d;
    EXPECT_TRUE(same_bits(r.result, comp::plus(comp::over(a, b), comp::over(a, b))));
}

TEST(ExprEval, PerFrameTransitionMatchesEagerDissolves) {
    comp::Image s_img(4, 2), d_img(4, 2);
    for (int x = 0; x < 4; ++x) {
        s_img.set(x, 0, {1.f, 0.f, 0.f, 1.f});
        d_img.set(x, 1, {0.f, 0.25f, 0.f, 0.5f});
    }
    expr::CompileOptions co;
    co.inputs = {"S", "D"};
    co.frames = true;
    expr::Script s = expr::compile("t = (frame-1)/47\nO = dissolve(S, t) plus dissolve(D, 1 - t)", "t.comp", co);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::Evaluator ev(s);
    for (int f : {1, 2, 24, 47, 48}) {
        double t = (double(f) - 1) / 47;
        comp::Image want = comp::plus(comp::dissolve(s_img, float(t)), comp::dissolve(d_img, float(1 - t)));
        EXPECT_TRUE(same_bits(ev.run({{"S", &s_img}, {"D", &d_img}}, f).result, want)) << "frame " << f;
    }
}

TEST(ExprEval, LoadReadsRelativeToTheScriptFolder) {
    const TempDir tmp("comp_expr_eval");
    const std::filesystem::path& dir = tmp.path();
    std::filesystem::create_directories(dir / "plates");
    comp::Image a(6, 4);
    a.set(2, 1, {0.25f, 0.5f, 0.125f, 0.5f});
    comp::WriteOptions float_exr;
    float_exr.data_type = "float";
    comp::write(a, (dir / "plates" / "a.exr").string(), float_exr);
    comp::Image b(6, 4);
    b.set(2, 1, {0.f, 0.f, 1.f, 1.f});
    {
        std::ofstream(dir / "shot.comp") << "P = load(\"plates/a.exr\")\nP over B\n";
    }
    expr::CompileOptions co;
    co.inputs = {"B"};
    expr::Script s = expr::compile_file((dir / "shot.comp").string(), co);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    comp::Image read_back = comp::read((dir / "plates" / "a.exr").string());
    comp::Image got = expr::evaluate(s, {{"B", &b}});
    EXPECT_TRUE(same_bits(got, comp::over(read_back, b)));
}

TEST(ExprEval, ARuntimeGraphErrorNamesTheStatement) {
    // Display windows that differ are no error (the result has B's frame): a layer moved past
    // the 32-bit range of a box is one the checker cannot see.
    comp::Image a(8, 8), b(4, 4);
    expr::CompileOptions co;
    co.inputs = {"A", "B"};
    expr::Script s = expr::compile("X = translate(A, 2147483647, 0) over B", "t.comp", co);
    ASSERT_TRUE(s.ok());
    try {
        expr::evaluate(s, {{"A", &a}, {"B", &b}});
        FAIL() << "expected comp::Error";
    } catch (const expr::ScriptError&) {
        FAIL() << "a runtime problem, not a script error";
    } catch (const comp::Error& e) {
        EXPECT_NE(std::string(e.what()).find("t.comp: line 1, col 1"), std::string::npos) << e.what();
    }
}

TEST(ExprEval, EvaluatingABadScriptThrowsScriptError) {
    expr::Script s = expr::compile("A over", "t.comp");
    EXPECT_THROW(expr::evaluate(s, {}), expr::ScriptError);
}

TEST(ExprEval, FramePatterns) {
    EXPECT_EQ(expr::expand_frame("a.####.exr", 7), "a.0007.exr");
    EXPECT_EQ(expr::expand_frame("a.#.exr", 12), "a.12.exr");
    EXPECT_EQ(expr::expand_frame("a.%04d.exr", 7), "a.0007.exr");
    EXPECT_EQ(expr::expand_frame("a.%d.exr", 7), "a.7.exr");
    EXPECT_EQ(expr::expand_frame("100%.exr", 7), "100%.exr");
    EXPECT_TRUE(expr::has_frame_pattern("x_%03d.png"));
    EXPECT_FALSE(expr::has_frame_pattern("x.png"));
}

namespace {

// A tiny 2D scene, s.json in `dir`: two overlapping rectangles, one sample per pixel.
// Returns the folder.
const std::filesystem::path& write_scene(const TempDir& dir) {
    std::ofstream(dir.path() / "s.json") << R"({
      "image": {"width": 16, "height": 12}, "samples": 1,
      "camera": {"ortho": {"left": -5, "right": 5, "bottom": -5, "top": 5, "near": -1, "far": 1}},
      "depth_test": false,
      "objects": [
        {"name": "Blue", "type": "rect2d", "left": -4, "right": 2.5, "bottom": -4, "top": 2.5, "color": [0.259, 0.259, 0.435, 0.8]},
        {"name": "Red", "type": "rect2d", "left": -3.5, "right": 3, "bottom": -3.5, "top": 3, "color": [1, 0.2, 0, 0.55]}
      ]})";
    return dir.path();
}

}  // namespace

TEST(ExprEval, RendersTheGraphSimplifiesAwayAreNeverDrawn) {
    // dissolve(X, 0) is clear and `clear(A, B)` nothing: their renders are planned (for the
    // extents) but not shaded. The matte in `Blue in R` is needed and is drawn.
    const TempDir tmp("comp_expr_render_lazy");
    const std::filesystem::path& dir = write_scene(tmp);
    expr::Script s = expr::compile(
        "R = render(\"s.json\", objects=[\"Red\"])\n"
        "B = render(\"s.json\", objects=[\"Blue\"])\n"
        "M = render(\"s.json\", pass=\"matte\")\n"
        "dissolve(R, 0) plus clear(M, R) plus B\n",
        "lazy.comp", {}, dir.string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::Evaluator ev(s);
    comp::Image got = ev.run({}).result;
    EXPECT_EQ(ev.stats().renders, 1) << "only B is drawn";
    auto scene = comp::raster::load_scene((dir / "s.json").string());
    comp::raster::RenderRequest blue_only;
    blue_only.objects = {"Blue"};
    EXPECT_TRUE(same_bits(got, comp::raster::render(*scene, blue_only)));
    // The rasterizer's planned extent is the data window it then renders.
    comp::raster::RenderRequest matte;
    matte.pass = comp::raster::Pass::Matte;
    EXPECT_EQ(comp::raster::plan(*scene, matte).extent(), comp::raster::render(*scene, matte).data());
}

TEST(ExprEval, RenderEachDistinctPassOnceAndOnlyWhatTheResultNeeds) {
    const TempDir tmp("comp_expr_render_once");
    const std::filesystem::path& dir = write_scene(tmp);
    expr::Script s = expr::compile(
        "R = render(\"s.json\", objects=[\"Red\"])\n"
        "B = render(\"s.json\", objects=[\"Blue\"])\n"
        "R2 = render(\"s.json\", objects=[\"Red\"])\n"
        "Unused = render(\"s.json\", pass=\"matte\")\n"
        "(R over B) plus R2\n",
        "r.comp", {}, dir.string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();  // a warning for Unused only
    expr::Evaluator ev(s);
    comp::Image got = ev.run({}).result;
    EXPECT_EQ(ev.stats().scenes_loaded, 1);
    EXPECT_EQ(ev.stats().renders, 2);
    auto scene = comp::raster::load_scene((dir / "s.json").string());
    comp::raster::RenderRequest red_only, blue_only;
    red_only.objects = {"Red"};
    blue_only.objects = {"Blue"};
    comp::Image red = comp::raster::render(*scene, red_only);
    comp::Image blue = comp::raster::render(*scene, blue_only);
    EXPECT_TRUE(same_bits(got, comp::plus(comp::over(red, blue), red)));
    ev.run({}, 2);  // another frame renders nothing again
    EXPECT_EQ(ev.stats().renders, 2);
}

TEST(ExprEval, StreamedRendersAreDrawnBandByBandIntoTheCompositeBitForBit) {
    const TempDir tmp("comp_expr_render_streamed");
    const std::filesystem::path& dir = write_scene(tmp);
    expr::Script s = expr::compile(
        "R = render(\"s.json\", objects=[\"Red\"])\n"
        "B = render(\"s.json\", objects=[\"Blue\"])\n"
        "R2 = render(\"s.json\", objects=[\"Red\"])\n"
        "(R over B) xor R2\n",
        "r.comp", {}, dir.string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::EvaluateOptions streaming;
    streaming.stream_renders = true;
    expr::Evaluator ev(s, streaming);
    expr::Lowered low = ev.lower({}, 0);
    ASSERT_EQ(low.streamed.size(), 2u) << "R and R2 are one render, streamed once";
    std::vector<comp::StreamInput> inputs;
    for (const expr::StreamedValue& v : low.streamed) {
        EXPECT_EQ(v.deep, nullptr);
        inputs.push_back({v.source.get(), v.band.get()});
    }
    EXPECT_EQ(ev.stats().renders, 2);
    comp::test::CollectSink sink(low.graph.display(low.result), low.graph.extent(low.result));
    const comp::StreamStats st = comp::stream(low.graph, low.result, inputs, sink, {}, 3);
    EXPECT_GT(st.bands, 2);
    expr::Evaluator whole(s);  // renders drawn whole, then composited
    EXPECT_TRUE(same_bits(sink.image, whole.run({}).result));
    // Without the option, lower() draws renders whole before the Graph runs, as before.
    expr::Evaluator kept(s);
    EXPECT_TRUE(kept.lower({}, 0).streamed.empty());
}

TEST(ExprEval, StreamedRendersTheGraphSimplifiesAwayAreDropped) {
    const TempDir tmp("comp_expr_render_streamed_lazy");
    const std::filesystem::path& dir = write_scene(tmp);
    expr::Script s = expr::compile("dissolve(render(\"s.json\", objects=[\"Red\"]), 0) plus render(\"s.json\", objects=[\"Blue\"])",
                                   "lazy.comp", {}, dir.string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::EvaluateOptions streaming;
    streaming.stream_renders = true;
    expr::Evaluator ev(s, streaming);
    const expr::Lowered low = ev.lower({}, 0);
    ASSERT_EQ(low.streamed.size(), 1u) << "only Blue is read";
    EXPECT_EQ(low.streamed[0].name, "render(\"s.json\", objects=[\"Blue\"])");
    EXPECT_EQ(ev.stats().renders, 1);
}

TEST(ExprEval, UnknownObjectIsAScriptErrorWithASuggestion) {
    const TempDir tmp("comp_expr_render_unknown");
    const std::filesystem::path& dir = write_scene(tmp);
    expr::Script s = expr::compile("render(\"s.json\", objects=[\"Redd\"])", "r.comp", {}, dir.string());
    ASSERT_TRUE(s.ok());
    expr::Evaluator ev(s);
    try {
        ev.check_scenes();
        FAIL() << "expected a ScriptError";
    } catch (const expr::ScriptError& e) {
        ASSERT_EQ(e.diagnostics().size(), 1u);
        EXPECT_EQ(e.diagnostics()[0].code, expr::Code::BadArgumentValue);
        EXPECT_EQ(e.diagnostics()[0].column, 27);
        EXPECT_EQ(e.diagnostics()[0].note, "did you mean 'Red'?");
    }
}

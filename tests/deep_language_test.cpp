// Depth and deep in the language (docs/deep.md, docs/language.md): the checker's deep type
// and its errors, evaluation by the deep library, the rasterizer's deep pass against its
// order-independent render, and the command reading and writing deep EXRs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "comp/composite.h"
#include "comp/deep.h"
#include "comp/depth.h"
#include "comp/expr/script.h"
#include "comp/io.h"
#include "comp/raster/render.h"
#include "support/compare.h"
#include "support/files.h"

namespace {

namespace expr = comp::expr;
using comp::Box;
using comp::DeepImage;
using comp::DeepSample;
using comp::Image;
using comp::test::max_abs_error;
using comp::test::TempDir;

// Random point samples, 0 to 4 a pixel, in random depth order.
DeepImage random_deep(unsigned seed, const Box& data) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> n(0, 4);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::vector<std::uint32_t> counts(std::size_t(data.area()));
    for (auto& c : counts) c = std::uint32_t(n(rng));
    DeepImage d(data, data, counts);
    for (DeepSample& s : d.all_samples()) {
        const float a = u(rng), z = 1 + 9 * u(rng);
        s = {u(rng) * a, u(rng) * a, u(rng) * a, a, z, z};
    }
    return d;
}

// D = random_deep(seed) over d_data and E = random_deep(seed + 1) over e_data, both in the
// display window `frame` (empty: each its own data window), written as float deep EXRs
// d.exr and e.exr in `dir`: the pair the command tests bind to D and E.
struct DeepPair {
    DeepImage d, e;
};
DeepPair write_deep_pair(const TempDir& dir, unsigned seed, const Box& d_data, const Box& e_data, const Box& frame = {}) {
    auto framed = [&](const DeepImage& x) {
        return frame.empty() ? x : DeepImage(frame, x.data(), x.offsets(), x.all_samples());
    };
    DeepPair p{framed(random_deep(seed, d_data)), framed(random_deep(seed + 1, e_data))};
    comp::write_deep(p.d, dir.file("d.exr"), "float");
    comp::write_deep(p.e, dir.file("e.exr"), "float");
    return p;
}

Image with_depth(const Box& frame, float z, const comp::Pixel& p) {
    Image img(frame, frame, comp::Init::Zero, true);
    for (int y = frame.y0; y < frame.y1; ++y)
        for (int x = frame.x0; x < frame.x1; ++x) {
            img.set(x, y, p);
            img.depth_row(y)[x - frame.x0] = z + 0.25f * float(x);
        }
    return img;
}

bool same(const DeepImage& a, const DeepImage& b) {
    if (!(a.data() == b.data()) || a.offsets() != b.offsets()) return false;
    return std::memcmp(a.all_samples().data(), b.all_samples().data(), a.all_samples().size() * sizeof(DeepSample)) == 0;
}

// The first diagnostic's "E206 at line:col".
std::string first(const expr::Script& s) {
    if (s.diagnostics.empty()) return "none";
    const auto& d = s.diagnostics.front();
    return std::string(expr::info(d.code).id) + " at " + std::to_string(d.line) + ":" + std::to_string(d.column);
}

expr::CompileOptions deep_inputs(std::vector<std::string> flat, std::vector<std::string> deep) {
    expr::CompileOptions o;
    o.inputs = flat;
    o.inputs.insert(o.inputs.end(), deep.begin(), deep.end());
    o.deep_inputs = deep;
    return o;
}

// --- the checker ---------------------------------------------------------------------

TEST(DeepLanguage, CheckerTypesDeepValues) {
    expr::Script s = expr::compile("M = D over E\nH = D out E\nT = tidy(M)\nF = flatten(H)\nF over X", "-e",
                                   deep_inputs({"X"}, {"D", "E"}));
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    EXPECT_EQ(s.statements[0].type, expr::Type::Deep);
    EXPECT_EQ(s.statements[1].type, expr::Type::Deep);
    EXPECT_EQ(s.statements[3].type, expr::Type::Image);
    EXPECT_TRUE(s.statements[3].has_z);
    EXPECT_FALSE(s.deep_result());
    EXPECT_TRUE(s.uses_depth());
    EXPECT_EQ(expr::type_name(expr::Type::Deep), "a deep image");
    // A deep result; deepen of a flat image with Z, or at a given depth.
    expr::Script r = expr::compile("deepen(X) over deepen(X over Y, 2.5)", "-e", deep_inputs({"X", "Y"}, {}));
    ASSERT_TRUE(r.ok()) << r.format_diagnostics();
    EXPECT_TRUE(r.deep_result());
    for (const char* name : {"flatten", "deepen", "tidy", "zover"}) EXPECT_TRUE(expr::is_reserved(name)) << name;
}

TEST(DeepLanguage, MixingDeepAndFlatIsE206AtItsLineAndColumnSayingHowToConvert) {
    expr::Script s = expr::compile("M = D over X\nM", "-e", deep_inputs({"X"}, {"D"}));
    EXPECT_EQ(first(s), "E206 at 1:5");
    EXPECT_NE(s.diagnostics.front().message.find("mixes a deep image on its left with a flat one"), std::string::npos)
        << s.diagnostics.front().message;
    EXPECT_NE(s.diagnostics.front().note.find("flatten("), std::string::npos);
    EXPECT_NE(s.diagnostics.front().note.find("deepen("), std::string::npos);
    // The function spelling too, and the flat side on the left.
    EXPECT_EQ(first(expr::compile("\n  out(X, D)", "-e", deep_inputs({"X"}, {"D"}))), "E206 at 2:3");
}

TEST(DeepLanguage, OperatorsWithoutADeepFormAndFlatFunctionsRefuseDeepImages) {
    auto o = deep_inputs({"X"}, {"D", "E"});
    expr::Script plus = expr::compile("D plus E", "-e", o);
    EXPECT_EQ(first(plus), "E206 at 1:1");
    EXPECT_NE(plus.diagnostics.front().message.find("has no deep form"), std::string::npos);
    expr::Script dark = expr::compile("darken(D, 0.5)", "-e", o);
    EXPECT_EQ(first(dark), "E206 at 1:8");
    EXPECT_NE(dark.diagnostics.front().note.find("flatten"), std::string::npos);
    EXPECT_EQ(first(expr::compile("translate(D, 1, 2)", "-e", o)), "E206 at 1:11");
    EXPECT_EQ(first(expr::compile("flatten(X)", "-e", o)), "E206 at 1:9");  // a flat image is flat already
    EXPECT_EQ(first(expr::compile("tidy(flatten(D))", "-e", o)), "E206 at 1:6");
    EXPECT_EQ(first(expr::compile("zover(D, X)", "-e", o)), "E206 at 1:7");
}

TEST(DeepLanguage, ZoverAndDeepenNeedImagesThatKeepZ) {
    auto o = deep_inputs({"X", "Y"}, {"D"});
    EXPECT_TRUE(expr::compile("zover(X, flatten(D)) over zover(load(\"a.exr\"), Y)", "-e", o).ok());
    expr::Script s = expr::compile("zover(X over Y, Y)", "-e", o);
    EXPECT_EQ(first(s), "E206 at 1:7");
    EXPECT_NE(s.diagnostics.front().note.find("render(pass=\"depth\")"), std::string::npos);
    EXPECT_EQ(first(expr::compile("flatten(deepen(darken(X, .5)))", "-e", o)), "E206 at 1:16");
    EXPECT_TRUE(expr::compile("flatten(deepen(darken(X, .5), 3))", "-e", o).ok());
    EXPECT_EQ(first(expr::compile("flatten(deepen(X, -1))", "-e", o)), "E209 at 1:19");
    EXPECT_EQ(first(expr::compile("flatten(deepen(X, 1, 2))", "-e", o)), "E205 at 1:22");
    EXPECT_EQ(first(expr::compile("zover(render(\"s.json\"), X)", "-e", o)), "E206 at 1:7");  // colour: no Z
}

TEST(DeepLanguage, DidYouMeanKnowsTheNewFunctions) {
    expr::Script s = expr::compile("flaten(D)", "-e", deep_inputs({}, {"D"}));
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.diagnostics.front().note, "did you mean 'flatten'?");
    EXPECT_EQ(expr::compile("deepn(X)", "-e", deep_inputs({"X"}, {})).diagnostics.front().note,
              "did you mean 'deepen'?");
    EXPECT_EQ(expr::compile("render(\"s.json\", pass=\"dep\")", "-e").diagnostics.front().note.substr(0, 12),
              "did you mean");
}

TEST(DeepLanguage, ADeepValueIsSavedAsADeepImage) {
    const Box data{0, 0, 7, 5};
    const DeepImage d = random_deep(1, data);
    expr::CompileOptions o = deep_inputs({}, {"D"});
    o.saves = {"M", "D", "F"};
    expr::Script s = expr::compile("M = D over D\nF = flatten(M)\nF", "-e", o);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    EXPECT_TRUE(s.save_is_deep(0));  // a deep statement
    EXPECT_TRUE(s.save_is_deep(1));  // a deep input
    EXPECT_FALSE(s.save_is_deep(2));
    expr::Evaluator ev(s);
    const expr::Evaluation r = ev.run({}, 0, {{"D", &d}});
    ASSERT_EQ(r.saved_deep.size(), 2u);
    EXPECT_TRUE(same(r.saved_deep.at("M"), comp::deep_merge(d, d)));
    EXPECT_TRUE(same(r.saved_deep.at("D"), d));
    ASSERT_EQ(r.saved.count("F"), 1u);
    EXPECT_TRUE(comp::test::same_bits(r.saved.at("F"), comp::flatten(comp::deep_merge(d, d))));
}

// --- evaluation ------------------------------------------------------------------------

TEST(DeepLanguage, EvaluatesWithTheDeepLibrary) {
    const Box data{0, 0, 7, 5};
    const DeepImage d = random_deep(1, data), e = random_deep(2, data);
    const Image x = with_depth(data, 2, {.1f, .2f, .3f, .5f}), y = with_depth(data, 4, {.4f, .1f, 0, .8f});
    const expr::Inputs flat{{"X", &x}, {"Y", &y}};
    const expr::DeepInputs deep{{"D", &d}, {"E", &e}};
    auto run = [&](const std::string& text) {
        expr::Script s = expr::compile(text, "-e", deep_inputs({"X", "Y"}, {"D", "E"}));
        EXPECT_TRUE(s.ok()) << s.format_diagnostics();
        expr::Evaluator ev(s);
        return ev.run(flat, 0, deep);
    };
    // Flattened merge and holdout: exactly the library's.
    EXPECT_TRUE(comp::test::same_bits(run("flatten(D over E) over X").result,
                                      comp::over(comp::flatten(comp::deep_merge(d, e)), x)));
    EXPECT_TRUE(comp::test::same_bits(run("flatten(D out E)").result, comp::flatten(comp::deep_holdout(d, e))));
    EXPECT_TRUE(comp::test::same_bits(run("zover(X, Y)").result, comp::zover(x, y)));
    // Deep results.
    expr::Evaluation merged = run("M = D over E\nM");
    ASSERT_TRUE(merged.deep.has_value());
    EXPECT_TRUE(same(*merged.deep, comp::deep_merge(d, e)));
    EXPECT_TRUE(same(*run("tidy(D)").deep, comp::tidy(d)));
    EXPECT_TRUE(same(*run("deepen(X)").deep, comp::deepen(x)));
    // deepen(X, z): every sample at z, of the composite evaluated through the Graph.
    const DeepImage at = *run("deepen(X over Y, 3)").deep;
    EXPECT_LE(max_abs_error(comp::flatten(at), comp::over(x, y)), 0.f);
    for (const DeepSample& sample : at.all_samples()) EXPECT_EQ(sample.z, 3.f);
    // A deep result is not a Graph.
    expr::Script s = expr::compile("D over E", "-e", deep_inputs({}, {"D", "E"}));
    expr::Evaluator ev(s);
    EXPECT_THROW(ev.lower(flat, 0), comp::Error);
    EXPECT_THROW(expr::evaluate(s, flat, 0), comp::Error);
}

TEST(DeepLanguage, LoadOfADeepFileIsDeep) {
    TempDir dir("comp-deep-lang");
    const Box data{0, 0, 6, 4};
    const auto [d, e] = write_deep_pair(dir, 3, data, data);
    expr::Script s = expr::compile("flatten(load(\"d.exr\") over load(\"e.exr\"))", "t.comp", {}, dir.path().string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::Evaluator ev(s);
    EXPECT_TRUE(comp::test::same_bits(ev.run({}).result, comp::flatten(comp::deep_merge(d, e))));
    EXPECT_EQ(ev.files(0).size(), 2u);
}

// --- the rasterizer's deep pass ------------------------------------------------------------

std::string crossing_scene() {
    return (std::filesystem::path(COMP_SOURCE_DIR) / "examples" / "04-transparency" / "order-independent.json").string();
}

// The cube passes through the rectangle: rendered apart as deep passes, merged and
// flattened, they are the order-independent render of both together; flat over in either
// order is not.
TEST(DeepRender, SeparateDeepPassesMergeToTheOrderIndependentRender) {
    using comp::raster::Pass;
    auto scene = comp::raster::load_scene(crossing_scene());
    for (int samples : {1, 4}) {
        auto deep = [&](const char* name) {
            return comp::raster::plan(*scene, {.pass = Pass::Deep, .objects = {name}, .lights = {}, .samples = samples}).draw_deep();
        };
        const DeepImage rect = deep("Rectangle1"), cube = deep("CrossingCube");
        const Image merged = comp::flatten(comp::deep_merge(rect, cube));
        const Image together = comp::raster::render(*scene, {.objects = {"Rectangle1", "CrossingCube"}, .lights = {}, .samples = samples});
        const Image r = comp::flatten(rect), c = comp::flatten(cube);
        const float over_rc = max_abs_error(comp::over(r, c), together), over_cr = max_abs_error(comp::over(c, r), together);
        EXPECT_GT(over_rc, 0.1f);
        EXPECT_GT(over_cr, 0.1f);
        if (samples == 1) {
            EXPECT_LE(max_abs_error(merged, together), 1e-5f);
            continue;
        }
        // Anti-aliased: equal within 1e-5 wherever every sample pass sees the same surfaces
        // (away from silhouettes and the line where the two cross); count the rest.
        int covered = 0, off = 0;
        const Box frame = together.display();
        for (int y = frame.y0; y < frame.y1; ++y)
            for (int x = frame.x0; x < frame.x1; ++x) {
                if (together.at(x, y)[3] == 0) continue;
                ++covered;
                for (int ch = 0; ch < 4; ++ch)
                    if (std::abs(merged.at(x, y)[ch] - together.at(x, y)[ch]) > 1e-5f) {
                        ++off;
                        break;
                    }
            }
        EXPECT_GT(covered, 10000);
        EXPECT_LT(off, covered / 20) << off << " of " << covered;
    }
}

TEST(DeepRender, DeepPassHasOneSampleALayerAtTheEyeDistance) {
    using comp::raster::Pass;
    auto scene = comp::raster::load_scene(crossing_scene());
    const DeepImage cube =
        comp::raster::plan(*scene, {.pass = Pass::Deep, .objects = {"CrossingCube"}, .lights = {}, .samples = 1}).draw_deep();
    std::uint32_t most = 0;
    for (std::size_t p = 0; p < cube.pixel_count(); ++p) most = std::max(most, cube.count(p));
    EXPECT_EQ(most, 2u);  // a closed convex cube: its near and its far faces
    for (const DeepSample& s : cube.all_samples()) {
        EXPECT_EQ(s.z, s.zback);
        EXPECT_GT(s.z, 25.f);  // the cube sits about 40 in front of the eye
        EXPECT_LT(s.z, 55.f);
        EXPECT_NEAR(s.a, 0.5f, 1e-6f);
    }
    // draw() of a deep plan is its flattening; draw_deep() of another pass is an error.
    auto plan = comp::raster::plan(*scene, {.pass = Pass::Deep, .objects = {"CrossingCube"}, .lights = {}, .samples = 1});
    EXPECT_TRUE(comp::test::same_bits(plan.draw(), comp::flatten(cube)));
    EXPECT_THROW(comp::raster::plan(*scene, {.objects = {"CrossingCube"}, .lights = {}}).draw_deep(), comp::Error);
}

// zover of two separately rendered depth passes in a script: the library's zover of the
// same renders, with Z kept in the result; and, away from edges, the Z of rendering both
// together (the library's claim, tests/depth_test.cpp).
TEST(DeepRender, ZoverOfDepthPassesInAScriptKeepsZ) {
    TempDir dir("comp-zover-script");
    comp::test::write_text(dir.path() / "s.json", R"({"image": {"width": 48, "height": 32}, "samples": 4,
        "camera": {"perspective": {"fovy": 40, "near": 1, "far": 50}, "lookat": {"eye": [0, 0, 10], "at": [0, 0, 0], "up": [0, 1, 0]}},
        "objects": [
          {"name": "P", "type": "sphere", "lit": false, "color": [1, 0, 0, 1], "transform": [{"translate": [-0.6, 0, 0]}, {"scale": 1.5}]},
          {"name": "Q", "type": "sphere", "lit": false, "color": [0, 1, 0, 1], "transform": [{"translate": [0.6, 0.2, 0.3]}, {"scale": 1.5}]}]})");
    expr::Script s = expr::compile(
        "zover(render(\"s.json\", pass=\"depth\", objects=[\"P\"]), render(\"s.json\", pass=\"depth\", objects=[\"Q\"]))",
        "t.comp", {}, dir.path().string());
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    expr::Evaluator ev(s);
    const Image z = ev.run({}).result;
    ASSERT_TRUE(z.has_depth());
    using comp::raster::Pass;
    auto scene = comp::raster::load_scene(dir.file("s.json"));
    auto depth = [&](std::vector<std::string> objects) {
        return comp::raster::render(*scene, {.pass = Pass::Depth, .objects = std::move(objects), .lights = {}});
    };
    EXPECT_TRUE(comp::test::same_bits(z, comp::zover(depth({"P"}), depth({"Q"}))));
    const Image both = depth({});
    int compared = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 48; ++x)
            if (z.at(x, y)[3] == 1 && both.at(x, y)[3] == 1) {
                EXPECT_NEAR(z.depth_at(x, y), both.depth_at(x, y), 1e-5f * both.depth_at(x, y));
                ++compared;
            }
    EXPECT_GT(compared, 100);
}

// --- the command -----------------------------------------------------------------------------

TEST(DeepCommand, BindsDeepFilesAndWritesADeepResult) {
    TempDir dir("comp-deep-cli");
    const Box data{0, 0, 5, 3};
    const auto [d, e] = write_deep_pair(dir, 5, data, data);
    auto r = comp::test::run_comp({"-e", "D over E", "D=d.exr", "E=e.exr", "--data-type", "float", "-o", "m.exr"}, dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(comp::is_deep_exr(dir.file("m.exr")));
    EXPECT_TRUE(same(comp::read_deep(dir.file("m.exr")), comp::deep_merge(d, e)));
    r = comp::test::run_comp({"-e", "flatten(D out E)", "D=d.exr", "E=e.exr", "--data-type", "float", "-o", "f.exr"},
                             dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_LE(max_abs_error(comp::read(dir.file("f.exr")), comp::flatten(comp::deep_holdout(d, e))), 0.f);
    // A deep result named .png is the user's option error, before anything is evaluated;
    // mixing is the script's.
    r = comp::test::run_comp({"-e", "D over E", "D=d.exr", "E=e.exr", "-o", "m.png"}, dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("written as a deep EXR"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "m.png"));
    r = comp::test::run_comp({"-e", "D over X", "D=d.exr", "X=f.exr", "-o", "x.exr"}, dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("E206"), std::string::npos) << r.err;
}

// flatten() of deep inputs streams: the files are read a band of rows at a time
// (comp::DeepBands) and the frame goes through comp::stream, with the same pixels and Z
// as the whole-image library calls, over several bands and unequal data windows.
TEST(DeepCommand, FlattenOfDeepInputsStreamsBandByBand) {
    TempDir dir("comp-deep-stream");
    const Box frame{0, 0, 2100, 70};  // wide enough for bands of 32 rows (comp::stream's ~1 MiB)
    const auto [d_framed, e_framed] = write_deep_pair(dir, 11, frame, Box{3, 9, 2037, 61}, frame);  // E: a smaller data window
    Image plate(frame, frame);
    for (int y = 0; y < frame.y1; ++y)
        for (int x = 0; x < frame.x1; ++x) plate.set(x, y, {0.1f, 0.2f, 0.3f, 1});
    comp::write(plate, dir.file("p.exr"));
    struct Case {
        std::string script;
        Image want;
    };
    const Image plate_read = comp::read(dir.file("p.exr"));
    const Case cases[] = {
        {"flatten(D over E)", comp::flatten(comp::deep_merge(d_framed, e_framed))},
        {"M = tidy(E) out D\nflatten(M) over P", comp::over(comp::flatten(comp::deep_holdout(comp::tidy(e_framed), d_framed)),
                                                            plate_read)},
    };
    for (const Case& c : cases) {
        auto r = comp::test::run_comp({"-v", "-e", c.script, "D=d.exr", "E=e.exr", "P=p.exr", "--data-type", "float",
                                       "-o", "f.exr"},
                                      dir.path());
        ASSERT_EQ(r.status, 0) << c.script << "\n" << r.err;
        EXPECT_NE(r.err.find("streamed: 3 bands of 32 rows"), std::string::npos) << c.script << "\n" << r.err;
        const Image got = comp::read(dir.file("f.exr"));
        EXPECT_TRUE(got.data() == c.want.data()) << c.script << ": " << comp::to_string(got.data());
        EXPECT_LE(max_abs_error(got, c.want), 0.f) << c.script;
    }
    // A flatten() result keeps its Z, as the whole path writes it.
    auto r = comp::test::run_comp({"-e", "flatten(D over E)", "D=d.exr", "E=e.exr", "--data-type", "float", "-o", "z.exr"},
                                  dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    const Image flat = comp::read(dir.file("z.exr"));
    const Image want = comp::flatten(comp::deep_merge(d_framed, e_framed));
    ASSERT_TRUE(flat.has_depth());
    for (int y = 0; y < frame.y1; y += 3)
        for (int x = 0; x < frame.x1; x += 7) EXPECT_EQ(flat.depth_at(x, y), want.depth_at(x, y)) << x << "," << y;
}

// A deep result of deep inputs is written band by band (comp::DeepWriter): the same file
// contents as write_deep of the whole merge; with --strict and a NaN in an input, no file.
TEST(DeepCommand, ADeepResultOfDeepInputsIsWrittenBandByBand) {
    TempDir dir("comp-deep-write");
    const Box frame{0, 0, 300, 150};
    const auto [d, e] = write_deep_pair(dir, 13, frame, Box{10, 5, 290, 140}, frame);
    auto r = comp::test::run_comp({"-v", "-e", "tidy(D) out E", "D=d.exr", "E=e.exr", "--data-type", "float", "-o", "m.exr"},
                                  dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("streamed deep: 3 bands of 64 rows"), std::string::npos) << r.err;
    EXPECT_TRUE(same(comp::read_deep(dir.file("m.exr")), comp::deep_holdout(comp::tidy(d), e)));
    // Bands out of order are the caller's error, and an uncommitted writer leaves nothing.
    {
        comp::DeepWriter w(dir.file("w.exr"), frame, frame);
        comp::DeepReader rd(dir.file("d.exr"));
        EXPECT_THROW(w.write(rd.read_rows(64, 128)), comp::Error);
        w.write(rd.read_rows(0, 64));
    }
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "w.exr"));
    DeepImage bad = d;
    bad.all_samples()[bad.sample_count() - 1].g = std::numeric_limits<float>::quiet_NaN();
    comp::write_deep(bad, dir.file("bad.exr"), "float");
    r = comp::test::run_comp({"-e", "D over E", "D=bad.exr", "E=e.exr", "--strict", "-o", "s.exr"}, dir.path());
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.err.find("--strict: input D"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "s.exr"));
}

TEST(DeepCommand, SavesADeepValueAsADeepEXR) {
    TempDir dir("comp-deep-save");
    const Box data{0, 0, 5, 3};
    const auto [d, e] = write_deep_pair(dir, 7, data, data);
    auto r = comp::test::run_comp({"-e", "M = D over E\nflatten(M)", "D=d.exr", "E=e.exr", "--save", "M=m.exr",
                                   "--data-type", "float", "-o", "f.exr"},
                                  dir.path());
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_TRUE(comp::is_deep_exr(dir.file("m.exr")));
    EXPECT_TRUE(same(comp::read_deep(dir.file("m.exr")), comp::deep_merge(d, e)));
    EXPECT_LE(max_abs_error(comp::read(dir.file("f.exr")), comp::flatten(comp::deep_merge(d, e))), 0.f);
    // A deep save named anything but .exr is refused before anything is evaluated or written.
    r = comp::test::run_comp({"-e", "M = D over E\nflatten(M)", "D=d.exr", "E=e.exr", "--save", "M=m.png", "-o",
                              "g.exr"},
                             dir.path());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--save M: a deep image is written as a deep EXR"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "m.png"));
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "g.exr"));
}

TEST(DeepCommand, NonFiniteDeepSamplesAreSaidOnceAndRefusedWithStrict) {
    TempDir dir("comp-deep-strict");
    const Box data{0, 0, 5, 3};
    DeepImage d = random_deep(9, data);
    ASSERT_GE(d.sample_count(), 2u);
    d.all_samples()[0].r = std::numeric_limits<float>::quiet_NaN();
    d.all_samples()[1].a = std::numeric_limits<float>::infinity();
    comp::write_deep(d, dir.file("bad.exr"), "float");
    comp::ReadReport report;
    comp::read_deep(dir.file("bad.exr"), report);
    EXPECT_EQ(report.nonfinite, 2);
    EXPECT_EQ(comp::count_nonfinite(d), 2);
    // Bound or load()ed: a warning that names the input and the count, the output written.
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"-e", "flatten(D)", "D=bad.exr", "-o", "f.exr"},
          std::vector<std::string>{"-e", "flatten(load(\"bad.exr\"))", "-o", "f.exr"}}) {
        std::filesystem::remove(dir.path() / "f.exr");
        auto r = comp::test::run_comp(args, dir.path());
        ASSERT_EQ(r.status, 0) << r.err;
        EXPECT_NE(r.err.find("warning: input"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("2 NaN/Inf values among R, G, B, A (kept as they are)"), std::string::npos) << r.err;
        EXPECT_TRUE(std::filesystem::exists(dir.path() / "f.exr"));
        // --strict: an error naming the file, nothing written.
        std::vector<std::string> strict = args;
        strict.back() = "s.exr";
        strict.push_back("--strict");
        r = comp::test::run_comp(strict, dir.path());
        EXPECT_NE(r.status, 0);
        EXPECT_NE(r.err.find("--strict: input"), std::string::npos) << r.err;
        EXPECT_FALSE(std::filesystem::exists(dir.path() / "s.exr"));
    }
}

}  // namespace

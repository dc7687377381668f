// The `comp` command, run as a program (COMP_EXE) on small EXR files written by the test:
// pixels against the eager API, exit codes, nothing written on failure, sequences, --save,
// --check, help, and the bad-script corpus in tests/data/scripts/bad.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/io.h"
#include "comp/ops.h"
#include "support/compare.h"
#include "support/files.h"

namespace fs = std::filesystem;

namespace {

using comp::test::same_bits;
using comp::test::slurp;
using Result = comp::test::CommandResult;

class Cli : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        std::replace(name.begin(), name.end(), '/', '_');  // parameterized: "Test/param"
        folder_.emplace("comp_cli_" + name);
        dir_ = folder_->path();
    }
    void TearDown() override {
        if (HasFailure()) folder_->keep();
    }

    // Runs comp with the arguments (each shell-quoted) in the test's folder.
    Result comp(const std::vector<std::string>& args) { return comp::test::run_comp(args, dir_); }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // A small image with a partial data window and alpha 0, 1 and between.
    comp::Image make(int seed, comp::Box data = {1, 1, 7, 5}) {
        comp::Image im(comp::Box{0, 0, 8, 6}, data);
        for (int y = data.y0; y < data.y1; ++y)
            for (int x = data.x0; x < data.x1; ++x) {
                int k = (x * 7 + y * 3 + seed) % 5;
                float a = k == 0 ? 0.f : k == 1 ? 1.f : 0.125f * float(k + seed % 3);
                im.set(x, y, {a * 0.5f, a * float((x + seed) % 4) / 4.f, a * 0.75f, a});
            }
        return im;
    }

    // Written as float EXR, so reading back is exact.
    comp::Image write(const std::string& name, const comp::Image& im) {
        comp::WriteOptions float_exr;
        float_exr.data_type = "float";
        comp::write(im, path(name), float_exr);
        return comp::read(path(name));
    }

    std::optional<comp::test::TempDir> folder_;
    fs::path dir_;
};

}  // namespace

TEST_F(Cli, NoArgumentsPrintsHelpAndExits2) {
    Result r = comp({});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("SCRIPT_FILE"), std::string::npos) << r.err;
}

TEST_F(Cli, HelpExplainsTheLanguageAndListsEveryOperatorFromTheTable) {
    Result r = comp({"--help"});
    EXPECT_EQ(r.status, 0);
    EXPECT_NE(r.out.find("associate to the left"), std::string::npos);
    for (const auto& row : comp::binary_ops()) {
        EXPECT_NE(r.out.find(std::string(row.name) + "(A, B)"), std::string::npos) << row.name;
        EXPECT_NE(r.out.find(std::string(row.formula)), std::string::npos) << row.formula;
    }
    for (const auto& row : comp::unary_ops()) EXPECT_NE(r.out.find(std::string(row.name) + "(X, "), std::string::npos);
}

TEST_F(Cli, SeedImage2MatchesTheEagerApi) {
    comp::Image ffire = write("ffire.exr", make(1)), bfire = write("bfire.exr", make(2, {0, 0, 8, 6}));
    comp::Image planet = write("planet.exr", make(3, {2, 0, 6, 6})), stars = write("stars.exr", make(4, {0, 2, 8, 6}));
    Result r = comp({"-e", "Image2 = (FFire plus (BFire out Planet)) over darken(Planet, .8) over Stars", "FFire=ffire.exr",
                     "BFire=bfire.exr", "Planet=planet.exr", "Stars=stars.exr", "-o", "image2.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::Image want = comp::over(comp::over(comp::plus(ffire, comp::out(bfire, planet)), comp::darken(planet, 0.8f)), stars);
    EXPECT_TRUE(same_bits(comp::read(path("image2.exr")), want));
}

TEST_F(Cli, SeedForegroundAndGlossyRoadMatchTheEagerApi) {
    // Porter & Duff's other two seed expressions, end to end on files with offset windows.
    comp::Image frgd = write("frgd.exr", make(11, {0, 3, 8, 6})), rock = write("rock.exr", make(12, {1, 1, 5, 5}));
    comp::Image fence = write("fence.exr", make(13)), shadow = write("shadow.exr", make(14, {2, 2, 8, 6}));
    comp::Image bkgd = write("bkgd.exr", make(15, {0, 0, 8, 6}));
    Result r = comp({"-e", "Foreground = FrgdGrass over Rock over Fence over Shadow over BkgdGrass", "FrgdGrass=frgd.exr",
                     "Rock=rock.exr", "Fence=fence.exr", "Shadow=shadow.exr", "BkgdGrass=bkgd.exr", "-o", "fg.exr",
                     "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    // One precedence, left associative: (((FrgdGrass over Rock) over Fence) over Shadow) over BkgdGrass.
    comp::Image fg = comp::over(comp::over(comp::over(comp::over(frgd, rock), fence), shadow), bkgd);
    EXPECT_TRUE(same_bits(comp::read(path("fg.exr")), fg));

    comp::Image puddle = write("puddle.exr", make(16, {3, 3, 7, 6})), post = write("post.exr", make(17, {0, 0, 4, 6}));
    comp::Image plant = write("plant.exr", make(18, {1, 0, 8, 4})), road = write("road.exr", make(19, {0, 1, 8, 6}));
    r = comp({"-e", "GlossyRoad = Puddle over (PostReflection atop (PlantReflection atop Road))", "Puddle=puddle.exr",
              "PostReflection=post.exr", "PlantReflection=plant.exr", "Road=road.exr", "-o", "road_out.exr",
              "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::Image glossy = comp::over(puddle, comp::atop(post, comp::atop(plant, road)));
    EXPECT_TRUE(same_bits(comp::read(path("road_out.exr")), glossy));
    EXPECT_EQ(comp::read(path("road_out.exr")).data(), comp::hull(puddle.data(), road.data()))
        << "atop stays inside Road; over adds Puddle";
}

TEST_F(Cli, ScriptFileWithSaveWritesIntermediatesToo) {
    comp::Image a = write("a.exr", make(5)), b = write("b.exr", make(6, {0, 0, 5, 6})), c = write("c.exr", make(7));
    std::ofstream(path("d.comp")) << "# Porter & Duff's first example\nAC = A in C\nD = AC over B\n";
    Result r = comp({"d.comp", "A=a.exr", "B=b.exr", "C=c.exr", "--save", "AC=ac.exr", "-o", "d.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    comp::Image ac = comp::in(a, c);
    EXPECT_TRUE(same_bits(comp::read(path("ac.exr")), ac));
    EXPECT_TRUE(same_bits(comp::read(path("d.exr")), comp::over(ac, b)));
}

TEST_F(Cli, DissolveTransitionOverFrames) {
    comp::Image s = write("s.exr", make(8)), d = write("d.exr", make(9, {0, 0, 8, 3}));
    std::ofstream(path("t.comp")) << "t = (frame-1)/47\nO = dissolve(S, t) plus dissolve(D, 1 - t)\n";
    Result r = comp({"t.comp", "S=s.exr", "D=d.exr", "--frames", "1-3", "-o", "o.####.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    for (int f = 1; f <= 3; ++f) {
        double t = (f - 1) / 47.0;
        comp::Image want = comp::plus(comp::dissolve(s, float(t)), comp::dissolve(d, float(1 - t)));
        EXPECT_TRUE(same_bits(comp::read(path("o.000" + std::to_string(f) + ".exr")), want)) << f;
    }
    EXPECT_EQ(r.err, "");  // stderr is not a terminal: no progress lines
}

TEST_F(Cli, FramePatternsInInputsAndPrintfStyle) {
    comp::Image p1 = write("p_01.exr", make(1)), p2 = write("p_02.exr", make(2));
    comp::Image bg = write("bg.exr", make(3, {0, 0, 8, 6}));
    Result r = comp({"-e", "P over BG", "P=p_%02d.exr", "BG=bg.exr", "--frames", "1-2", "-o", "out_%02d.exr", "--data-type",
                     "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("out_01.exr")), comp::over(p1, bg)));
    EXPECT_TRUE(same_bits(comp::read(path("out_02.exr")), comp::over(p2, bg)));
}

TEST_F(Cli, AParameterLeavingItsRangeInAnyFrameFailsBeforeAnyFrameIsWritten) {
    write("s.exr", make(8));
    write("d.exr", make(9));
    Result r = comp({"-e", "t = (frame-1)/2; dissolve(S, t) plus dissolve(D, 1 - t)", "S=s.exr", "D=d.exr", "--frames", "1-4",
                     "-o", "o.####.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("E209"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at frame 4"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("o.0001.exr")));
}

TEST_F(Cli, FrameWithoutFramesIsAScriptError) {
    write("s.exr", make(8));
    Result r = comp({"-e", "dissolve(S, frame / 10)", "S=s.exr", "-o", "o.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("E210"), std::string::npos) << r.err;
}

TEST_F(Cli, SequenceOutputWithoutAPatternIsAUsageError) {
    write("s.exr", make(8));
    Result r = comp({"-e", "S", "S=s.exr", "--frames", "1-2", "-o", "o.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_FALSE(fs::exists(path("o.exr")));
}

TEST_F(Cli, FailuresLeaveAnExistingOutputUntouched) {
    write("a.exr", make(1));
    comp::write(comp::Image(4, 4), path("small.exr"));
    std::ofstream(path("keep.exr")) << "precious";
    // Script error, runtime error (missing file), runtime error (a layer moved out of range).
    EXPECT_EQ(comp({"-e", "A over", "A=a.exr", "-o", "keep.exr"}).status, 2);
    EXPECT_EQ(comp({"-e", "A over B", "A=a.exr", "B=missing.exr", "-o", "keep.exr"}).status, 1);
    Result r = comp({"-e", "translate(A, 2147483647, 0) over S", "A=a.exr", "S=small.exr", "-o", "keep.exr", "--save",
                     "A=saved.exr"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("32-bit range"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(path("keep.exr")), "precious");
    EXPECT_FALSE(fs::exists(path("saved.exr")));
}

TEST_F(Cli, CheckValidatesWithoutWriting) {
    write("a.exr", make(1));
    write("b.exr", make(2));
    Result r = comp({"--check", "-e", "A over B", "A=a.exr", "B=b.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    r = comp({"--check", "-e", "A over B", "A=a.exr", "B=nope.exr"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("nope.exr"), std::string::npos) << r.err;
    r = comp({"--check", "-e", "A ovr B", "A=a.exr", "B=b.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(comp({"--check", "-e", "load(\"missing.exr\")"}).status, 1);
}

TEST_F(Cli, UsageErrorsExit2) {
    write("a.exr", make(1));
    EXPECT_EQ(comp({"-e", "A", "A=a.exr"}).status, 2);                                      // no -o
    EXPECT_EQ(comp({"-e", "A", "A=a.exr", "-o", "x.exr", "--data-type", "int7"}).status, 2);  // bad type
    EXPECT_EQ(comp({"-e", "A", "Aa.exr", "-o", "x.exr"}).status, 2);                          // not NAME=FILE
    EXPECT_EQ(comp({"-e", "A", "A=a.exr", "-o", "x.exr", "--frames", "3-1"}).status, 2);
    EXPECT_EQ(comp({"-e", "A", "A=a.exr", "-o", "x.exr", "--bogus"}).status, 2);
    EXPECT_EQ(comp({"-e", "A", "A=a.exr", "-o", "x.exr", "--colorspace", "Q=sRGB"}).status, 2);
    EXPECT_EQ(comp({"missing.comp", "-o", "x.exr"}).status, 1);  // an unreadable script file
    EXPECT_FALSE(fs::exists(path("x.exr")));
}

TEST_F(Cli, WarningsDoNotFail) {
    comp::Image a = write("a.exr", make(1));
    write("b.exr", make(2));
    Result r = comp({"-e", "A", "A=a.exr", "B=b.exr", "-o", "x.exr", "--data-type", "float"});
    EXPECT_EQ(r.status, 0);
    EXPECT_NE(r.err.find("W301"), std::string::npos) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("x.exr")), a));
}

TEST_F(Cli, VerbosePrintsTheDagAndTimes) {
    write("a.exr", make(1));
    write("b.exr", make(2));
    Result r = comp({"-v", "-e", "X = A over B; X in X", "A=a.exr", "B=b.exr", "-o", "x.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("over(%"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("time:"), std::string::npos) << r.err;
}

// After the DAG, -v prints the compiled program that ran: per band when streaming, per value
// with --save.
TEST_F(Cli, VerbosePrintsTheCompiledProgramAfterTheDag) {
    write("a.exr", make(1));
    write("b.exr", make(2));
    Result r = comp({"-v", "-e", "X = A over B; X in B", "A=a.exr", "B=b.exr", "-o", "x.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    std::size_t dag = r.err.find("in(%"), program = r.err.find("program for [1,7)x[1,5): "), result = r.err.find("result:");
    ASSERT_NE(program, std::string::npos) << r.err;
    EXPECT_LT(dag, program) << r.err;
    EXPECT_LT(program, result) << r.err;
    EXPECT_NE(r.err.find("in place in the output"), std::string::npos) << r.err;
    r = comp({"-v", "-e", "X = A over B; X in B", "A=a.exr", "B=b.exr", "-o", "x.exr", "--save", "X=s.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("# X\nprogram for "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("# result\nprogram for "), std::string::npos) << r.err;
}

TEST_F(Cli, ListOperatorsMarkdownIsWhatTheLanguageDocContains) {
    Result r = comp({"--list-operators", "--markdown"});
    ASSERT_EQ(r.status, 0);
    std::string doc = slurp(fs::path(COMP_SOURCE_DIR) / "docs" / "language.md");
    EXPECT_NE(doc.find(r.out), std::string::npos)
        << "docs/language.md is out of date: paste the output of `comp --list-operators --markdown`:\n" << r.out;
}

TEST_F(Cli, ColorspaceOverridesForBindingsAndLoadStatements) {
    comp::Image im(comp::Box{0, 0, 4, 2}, comp::Box{0, 0, 4, 2});
    for (int x = 0; x < 4; ++x) im.set(x, 0, {0.2f * float(x), 0.1f, 0.05f, 1.f});
    comp::write(im, path("a.png"));  // 8-bit: sRGB-encoded by default
    comp::ReadOptions linear;
    linear.colorspace = "linear";
    comp::Image as_linear = comp::read(path("a.png"), linear);
    comp::Image as_srgb = comp::read(path("a.png"));
    ASSERT_FALSE(same_bits(as_linear, as_srgb));
    Result r = comp({"-e", "A", "A=a.png", "--colorspace", "A=linear", "-o", "x.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("x.exr")), as_linear));
    std::ofstream(path("l.comp")) << "L = load(\"a.png\")\nL\n";
    r = comp({"l.comp", "-o", "y.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("y.exr")), as_srgb));
    r = comp({"l.comp", "--colorspace", "L=linear", "-o", "z.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("z.exr")), as_linear));
}

TEST_F(Cli, ThreadsAndCompressionDoNotChangePixels) {
    comp::Image a = write("a.exr", make(1)), b = write("b.exr", make(2, {0, 0, 8, 6}));
    Result r = comp({"-e", "A atop B", "A=a.exr", "B=b.exr", "--threads", "1", "--compression", "zip", "-o", "x.exr",
                     "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("x.exr")), comp::atop(a, b)));
}

TEST_F(Cli, LoadPathsFollowTheFrameAndTheScriptFolder) {
    fs::create_directories(dir_ / "shot" / "plates");
    comp::Image p1 = write("shot/plates/p.0001.exr", make(1)), p2 = write("shot/plates/p.0002.exr", make(2));
    comp::Image b = write("b.exr", make(3, {0, 0, 8, 6}));
    std::ofstream(path("shot/s.comp")) << "P = load(\"plates/p.####.exr\")\nk = frame / 4\ndarken(P, k) over B\n";
    Result r = comp({"-v", "shot/s.comp", "B=b.exr", "--frames", "1-2", "-o", "o.####.exr", "--data-type", "float"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bits(comp::read(path("o.0001.exr")), comp::over(comp::darken(p1, 0.25f), b)));
    EXPECT_TRUE(same_bits(comp::read(path("o.0002.exr")), comp::over(comp::darken(p2, 0.5f), b)));
    EXPECT_NE(r.err.find("# k = 0.5"), std::string::npos) << r.err;  // -v shows the folded numbers
}

TEST_F(Cli, AMissingFrameOfAnInputFailsBeforeAnyFrameIsWritten) {
    write("p.0001.exr", make(1));
    write("p.0002.exr", make(2));  // p.0003.exr is missing
    Result r = comp({"-e", "P", "P=p.####.exr", "--frames", "1-3", "-o", "o.####.exr"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("p.0003.exr"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("o.0001.exr")));
}

TEST_F(Cli, AStreamedPngSaysWhatItClampedAndStrictWritesNothing) {
    comp::Image hot(comp::Box{0, 0, 8, 6}, comp::Box{0, 0, 8, 6});
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) hot.set(x, y, {x < 2 ? 3.f : 0.5f, 0.25f, 0.25f, 1.f});
    write("hot.exr", hot);
    Result r = comp({"-e", "A over A", "A=hot.exr", "-o", "hot.png"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("hot.png: 12 values outside [0, 1] clamped by the uint8 format"), std::string::npos) << r.err;
    r = comp({"--strict", "-e", "A over A", "A=hot.exr", "-o", "strict.png"});
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_NE(r.err.find("strict.png: not written (--strict)"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(path("strict.png")));
}

TEST_F(Cli, AOneFrameRenderIsDrawnIntoTheCompositeBandByBand) {
    // The shadowed, textured example scene at 1024 x 1024 over a plate of that size.
    std::string scene = slurp(fs::path(COMP_SOURCE_DIR) / "examples" / "scenes" / "shadow.json");
    const std::string size = R"("width": 256, "height": 256)";
    ASSERT_NE(scene.find(size), std::string::npos);
    scene.replace(scene.find(size), size.size(), R"("width": 1024, "height": 1024)");
    comp::test::write_text(path("shot.json"), scene);
    comp::Image plate(comp::Box{0, 0, 1024, 1024}, comp::Box{0, 0, 1024, 1024});
    for (int y = 0; y < 1024; ++y)
        for (int x = 0; x < 1024; ++x) plate.set(x, y, {0.25f * float(x % 3), 0.5f, 0.125f * float(y % 5), 1.f});
    write("p.exr", plate);
    const std::string over = "render(\"shot.json\", objects=[\"Box\", \"Floor\"]) over P";
    Result streamed = comp({"-v", "-e", over, "P=p.exr", "-o", "streamed.exr"});
    ASSERT_EQ(streamed.status, 0) << streamed.err;
    // A --save evaluates the frame whole: the render drawn whole first, then composited.
    Result whole = comp({"-e", "X = " + over + "\nX", "P=p.exr", "--save", "X=whole.exr", "-o", "w.exr"});
    ASSERT_EQ(whole.status, 0) << whole.err;
    EXPECT_TRUE(same_bits(comp::read(path("streamed.exr")), comp::read(path("whole.exr"))));
    // 16 bands of 64 rows; the render's 16 MiB never held whole: the plate's band, the
    // render's and two output bands (one being written while the next is composited; 4 MiB)
    // and the light's 1024 x 1024 shadow map (4 MiB).
    const std::string line = "streamed: 16 bands of 64 rows; band buffers and decoders ";
    const std::size_t at = streamed.err.find(line);
    ASSERT_NE(at, std::string::npos) << streamed.err;
    EXPECT_LT(std::stod(streamed.err.substr(at + line.size())), 9.0) << streamed.err;
}

TEST_F(Cli, DiagnosticsAreForPeopleAndAllReported) {
    write("a.exr", make(1));
    Result r = comp({"-e", "X = A over Plannet\nY = dissolve(X, 1.5)\nY over )", "A=a.exr", "-o", "o.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err,
              "-e: line 1, col 12: error E201: undefined name 'Plannet'\n"
              "  1 | X = A over Plannet\n"
              "    |            ^~~~~~~\n"
              "-e: line 2, col 17: error E209: dissolve's sigma must be in [0, 1], got 1.5\n"
              "  2 | Y = dissolve(X, 1.5)\n"
              "    |                 ^~~\n"
              "-e: line 3, col 8: error E104: expected an image after 'over', found ')'\n"
              "  3 | Y over )\n"
              "    |        ^\n");
    EXPECT_FALSE(fs::exists(path("o.exr")));
}

// The corpus: one test per file, so CTest can run them side by side (each run of the
// command costs its start-up, mostly the dynamic loader).
std::vector<std::string> corpus(const char* kind) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(fs::path(COMP_SOURCE_DIR) / "tests" / "data" / "scripts" / kind))
        if (e.path().extension() == ".comp") files.push_back(e.path().stem().string());
    std::sort(files.begin(), files.end());
    return files;
}

class CliCorpus : public Cli, public ::testing::WithParamInterface<std::string> {
  protected:
    void write_inputs() {
        write("a.exr", make(1));
        write("b.exr", make(2));
        write("c.exr", make(3));
    }
    fs::path script(const char* kind) const {
        return fs::path(COMP_SOURCE_DIR) / "tests" / "data" / "scripts" / kind / (GetParam() + ".comp");
    }
};

class BadScript : public CliCorpus {};
class GoodScript : public CliCorpus {};

// Each bad script names its expected code on its first line ("# expect: E201") and must
// fail with exit 2, print that code with a line and column, and write nothing.
TEST_P(BadScript, FailsCleanlyWithExit2AndNoOutput) {
    write_inputs();
    std::string text = slurp(script("bad"));
    ASSERT_EQ(text.rfind("# expect: ", 0), 0u) << "first line must be '# expect: CODE'";
    std::string expect = text.substr(10, 4);
    Result r = comp({script("bad").string(), "A=a.exr", "B=b.exr", "C=c.exr", "-o", "out.exr"});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(fs::exists(path("out.exr")));
    EXPECT_NE(r.err.find("error " + expect + ":"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(", col "), std::string::npos) << r.err;
}

TEST_P(GoodScript, RunsAndWrites) {
    write_inputs();
    Result r = comp({script("good").string(), "A=a.exr", "B=b.exr", "C=c.exr", "-o", "out.exr"});
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(path("out.exr")));
}

auto file_name = [](const ::testing::TestParamInfo<std::string>& info) { return info.param; };
INSTANTIATE_TEST_SUITE_P(Corpus, BadScript, ::testing::ValuesIn(corpus("bad")), file_name);
INSTANTIATE_TEST_SUITE_P(Corpus, GoodScript, ::testing::ValuesIn(corpus("good")), file_name);

TEST(CliCorpusSize, HasEnoughScripts) {
    EXPECT_GE(corpus("bad").size(), 30u);
    EXPECT_GE(corpus("good").size(), 3u);
}

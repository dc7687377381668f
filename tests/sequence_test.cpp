// Sequences through the `comp` command (cli/frames.cpp, cli/sequence.cpp): frame lists,
// the hint for a pattern without --frames, every missing input reported at once,
// --skip-missing, --resume, --task shares, and frames in parallel giving the same bytes as
// frames one after another (a 48-frame dissolve, a 24-frame render-and-composite), and the
// progress lines on a terminal (a pseudo-terminal here) for a sequence and for one long frame.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "comp/expr/script.h"
#include "comp/io.h"
#include "support/files.h"
#include "support/images.h"

namespace fs = std::filesystem;

namespace {

using Result = comp::test::CommandResult;

const std::string dissolve = "t = (frame - 1) / 47; dissolve(S, t) plus dissolve(D, 1 - t)";

class Sequence : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        folder_.emplace("comp_sequence_" + name);
        dir_ = folder_->path();
    }
    void TearDown() override {
        if (HasFailure()) folder_->keep();
    }
    Result comp(const std::vector<std::string>& args) { return comp::test::run_comp(args, dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string frame_file(const std::string& pattern, int f) const { return path(comp::expr::expand_frame(pattern, f)); }
    bool exists(const std::string& name) const { return fs::exists(dir_ / name); }

    // Frames `frames` of a sequence of small random float EXRs named by `pattern`.
    void write_sequence(const std::string& pattern, int first, int last, int seed) {
        std::mt19937 rng{unsigned(seed)};
        comp::WriteOptions float_exr;
        float_exr.data_type = "float";
        for (int f = first; f <= last; ++f)
            comp::write(comp::test::random_image(rng, {0, 0, 24, 16}, {1, 2, 23, 15}), frame_file(pattern, f), float_exr);
    }
    // The frames of `pattern` that exist among 0..99.
    std::vector<int> written(const std::string& pattern) const {
        std::vector<int> out;
        for (int f = 0; f < 100; ++f)
            if (fs::exists(frame_file(pattern, f))) out.push_back(f);
        return out;
    }
    // Every frame of `a` has the same bytes as that frame of `b`.
    void expect_same_files(const std::string& a, const std::string& b, int first, int last) const {
        for (int f = first; f <= last; ++f) {
            const std::string x = comp::test::slurp(frame_file(a, f)), y = comp::test::slurp(frame_file(b, f));
            EXPECT_FALSE(x.empty()) << frame_file(a, f);
            EXPECT_TRUE(x == y) << "frame " << f << ": " << frame_file(a, f) << " differs from " << frame_file(b, f);
        }
    }

    // Runs `env comp args` in the folder with stderr on a pseudo-terminal (so comp's isatty(2)
    // holds, as on a user's terminal); what comp wrote there (each "\n" arrives as "\r\n").
    std::string comp_on_terminal(const std::vector<std::string>& args, const std::string& env = "") {
        const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
        EXPECT_GE(master, 0);
        if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) return "no pseudo-terminal";
        const std::string terminal = ::ptsname(master);
        const int held = ::open(terminal.c_str(), O_RDWR | O_NOCTTY);  // so the master never reads EIO
        std::string cmd = "cd " + comp::test::quote(dir_.string()) + " && " + env + " " + comp::test::quote(COMP_EXE);
        for (const auto& a : args) cmd += " " + comp::test::quote(a);
        cmd += " >stdout.txt 2>" + terminal;
        std::atomic<bool> done = false;
        std::thread command([&] {
            EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
            done = true;
        });
        std::string got;
        for (;;) {
            const bool finished = done;  // before the poll: what it wrote is in the terminal by now
            pollfd p{master, POLLIN, 0};
            char buf[4096];
            const ssize_t n = ::poll(&p, 1, 50) > 0 ? ::read(master, buf, sizeof buf) : 0;
            if (n > 0) got.append(buf, std::size_t(n));
            else if (finished) break;
        }
        command.join();
        ::close(held);
        ::close(master);
        return got;
    }
    bool has(const std::string& text, const std::string& part) const { return text.find(part) != std::string::npos; }

    std::optional<comp::test::TempDir> folder_;
    fs::path dir_;
};

TEST_F(Sequence, ASequenceOnATerminalShowsFramesDoneAndItsRateQuietWithVerbose) {
    write_sequence("s.####.exr", 1, 3, 20);
    const std::string line = comp_on_terminal({"-e", "S", "S=s.####.exr", "--frames", "1-3", "-o", "o.####.exr"});
    EXPECT_TRUE(has(line, "\rcomp: 1/3 frames, ")) << line;
    EXPECT_TRUE(has(line, "\rcomp: 3/3 frames, ")) << line;
    EXPECT_TRUE(has(line, " frames/s, ETA ")) << line;
    EXPECT_FALSE(has(line, "bands")) << "a sequence's frames have no band line of their own:\n" << line;
    const std::string verbose =
        comp_on_terminal({"-v", "-e", "S", "S=s.####.exr", "--frames", "1-3", "-o", "v.####.exr"});
    EXPECT_TRUE(has(verbose, "frame 3:")) << verbose;
    EXPECT_FALSE(has(verbose, "frames/s")) << verbose;
    // Not a terminal: nothing.
    EXPECT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-3", "-o", "n.####.exr"}).err, "");
}

TEST_F(Sequence, ALongFrameOnATerminalShowsItsBandsDone) {
    // 256 x 1024 pixels: stream() takes bands of 256 rows (about 1 MiB), so 4 bands.
    std::mt19937 rng{21};
    for (const char* name : {"a.exr", "b.exr"})
        comp::write(comp::test::random_image(rng, {0, 0, 256, 1024}, {0, 0, 256, 1024}), path(name));
    const std::vector<std::string> args = {"-e", "A over B", "A=a.exr", "B=b.exr", "-o"};
    auto with = [&](const std::string& out) {
        std::vector<std::string> a = args;
        a.push_back(out);
        return a;
    };
    // COMP_PROGRESS_DELAY=0: a line from the first band on, as a frame past its first second.
    const std::string line = comp_on_terminal(with("o.exr"), "COMP_PROGRESS_DELAY=0");
    EXPECT_TRUE(has(line, "\rcomp: 1/4 bands (25%), ETA ")) << line;
    EXPECT_TRUE(has(line, "\rcomp: 4/4 bands (100%), ")) << line;
    EXPECT_TRUE(has(line, "\r\n")) << "the line is ended once the frame is written:\n" << line;
    EXPECT_TRUE(exists("o.exr"));
    // A frame shorter than the delay (1 s by default) shows nothing; nor does -v, nor a file.
    EXPECT_EQ(comp_on_terminal(with("quick.exr"), "COMP_PROGRESS_DELAY=5"), "");
    EXPECT_FALSE(has(comp_on_terminal({"-v", "-e", "A over B", "A=a.exr", "B=b.exr", "-o", "v.exr"},
                                      "COMP_PROGRESS_DELAY=0"),
                     "bands ("));
    EXPECT_EQ(comp::test::run("cd " + comp::test::quote(dir_.string()) + " && COMP_PROGRESS_DELAY=0 " +
                                  comp::test::quote(COMP_EXE) + " -e 'A over B' A=a.exr B=b.exr -o f.exr",
                              dir_ / "log.txt"),
              0);
    EXPECT_EQ(comp::test::slurp(dir_ / "log.txt"), "");
}

TEST_F(Sequence, FrameListsWithStepsAndListsWriteExactlyTheirFrames) {
    write_sequence("s.####.exr", 1, 20, 1);
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-10x3", "-o", "a.####.exr"}).status, 0);
    EXPECT_EQ(written("a.####.exr"), (std::vector<int>{1, 4, 7, 10}));
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "2,5,11-13", "-o", "b.####.exr"}).status, 0);
    EXPECT_EQ(written("b.####.exr"), (std::vector<int>{2, 5, 11, 12, 13}));
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "20 1-3x2", "-o", "c.####.exr"}).status, 0);
    EXPECT_EQ(written("c.####.exr"), (std::vector<int>{1, 3, 20}));
}

TEST_F(Sequence, BadFrameListsAreUsageErrorsNamingTheOption) {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"1-5,3", "--frames 1-5,3: frame 3 is listed twice"},
        {"1-9x0", "--frames 1-9x0: the step of 1-9x0 must be at least 1"},
        {"1-9x", "--frames: expected A-B"},
        {"1,,2", "--frames: expected A-B"},
        {"5x2", "--frames: expected A-B"},
        {"9-3x2", "--frames: the range 9-3x2 runs backwards"},
        {"1-600000,700000-1200000", "1100001 frames, more than 1000000 in one run"},
    };
    for (const auto& [list, message] : cases) {
        Result r = comp({"-e", "S", "S=s.####.exr", "--frames", list, "-o", "o.####.exr"});
        EXPECT_EQ(r.status, 2) << list;
        EXPECT_NE(r.err.find(message), std::string::npos) << list << ": " << r.err;
    }
    EXPECT_TRUE(written("o.####.exr").empty());
}

TEST_F(Sequence, APatternWithoutFramesGetsAHint) {
    write_sequence("s.exr", 0, 0, 2);
    Result r = comp({"-e", "S", "S=s.exr", "-o", "o.####.exr"});
    EXPECT_EQ(r.status, 0);
    EXPECT_NE(r.err.find("hint: 'o.####.exr' has a frame pattern"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--frames"), std::string::npos) << r.err;
    Result quiet = comp({"-e", "S", "S=s.exr", "-o", "o.exr"});
    EXPECT_EQ(quiet.err, "");
    // A load() in the script: the same hint, once for a path loaded twice, saying it reads frame 0.
    fs::copy_file(path("s.exr"), path("p.0000.exr"));
    Result load = comp({"-e", "load(\"p.####.exr\") over load(\"p.####.exr\")", "-o", "l.exr"});
    EXPECT_EQ(load.status, 0) << load.err;
    EXPECT_NE(load.err.find("hint: load(\"p.####.exr\") has a frame pattern"), std::string::npos) << load.err;
    EXPECT_NE(load.err.find("reads frame 0 (p.0000.exr)"), std::string::npos) << load.err;
    EXPECT_EQ(load.err.find("hint", load.err.find("hint") + 1), std::string::npos) << "said twice:\n" << load.err;
    EXPECT_EQ(comp({"-e", "load(\"p.####.exr\")", "--frames", "0", "-o", "f.####.exr"}).err, "");
}

TEST_F(Sequence, EveryMissingInputFrameIsReportedAtOnceAndNothingIsWritten) {
    write_sequence("s.####.exr", 1, 10, 3);
    write_sequence("d.####.exr", 1, 10, 4);
    fs::remove(path("s.0003.exr"));
    fs::remove(path("d.0007.exr"));
    fs::remove(path("d.0008.exr"));
    for (bool check : {false, true}) {
        std::vector<std::string> args{"-e", "S over D", "S=s.####.exr", "D=d.####.exr", "--frames", "1-10"};
        if (check)
            args.push_back("--check");
        else
            args.insert(args.end(), {"-o", "o.####.exr"});
        Result r = comp(args);
        EXPECT_EQ(r.status, 1);
        for (const char* name : {"s.0003.exr", "d.0007.exr", "d.0008.exr"})
            EXPECT_NE(r.err.find(name), std::string::npos) << name << " in " << r.err;
        EXPECT_NE(r.err.find("frames 3,7,8 (3 of 10) miss inputs"), std::string::npos) << r.err;
    }
    EXPECT_TRUE(written("o.####.exr").empty());
}

TEST_F(Sequence, SkipMissingWritesTheOtherFramesAndExitsOne) {
    write_sequence("s.####.exr", 1, 8, 5);
    fs::remove(path("s.0002.exr"));
    fs::remove(path("s.0006.exr"));
    Result r = comp({"-e", "S", "S=s.####.exr", "--frames", "1-8", "-o", "o.####.exr", "--skip-missing"});
    EXPECT_EQ(r.status, 1);
    EXPECT_EQ(written("o.####.exr"), (std::vector<int>{1, 3, 4, 5, 7, 8}));
    EXPECT_NE(r.err.find("frames 2,6 were not written (inputs missing)"), std::string::npos) << r.err;
}

TEST_F(Sequence, ResumeSkipsCompleteUpToDateFramesAndRedoesTheRest) {
    write_sequence("s.####.exr", 1, 6, 6);
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-6", "-o", "o.####.exr"}).status, 0);
    const std::string reference = comp::test::slurp(path("o.0005.exr"));
    // Frame 2's output is gone (a killed task), frame 4's is empty (not written by comp),
    // frame 5's input changed after its output was written.
    fs::remove(path("o.0002.exr"));
    comp::test::write_text(path("o.0004.exr"), "");
    const auto old = fs::last_write_time(path("o.0001.exr"));
    fs::last_write_time(path("s.0005.exr"), fs::last_write_time(path("o.0005.exr")) + std::chrono::seconds(5));
    Result r = comp({"-e", "S", "S=s.####.exr", "--frames", "1-6", "-o", "o.####.exr", "--resume"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("--resume: frames 1,3,6 (3 of 6) are written and up to date"), std::string::npos) << r.err;
    EXPECT_EQ(fs::last_write_time(path("o.0001.exr")), old);  // not rewritten
    EXPECT_GT(fs::file_size(path("o.0004.exr")), 0u);
    EXPECT_EQ(comp::test::slurp(path("o.0005.exr")), reference);  // rewritten, same bytes
    EXPECT_EQ(written("o.####.exr"), (std::vector<int>{1, 2, 3, 4, 5, 6}));
}

TEST_F(Sequence, TasksShareTheFramesWithoutOverlapAndMatchOneRun) {
    write_sequence("s.####.exr", 1, 11, 7);
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-11", "-o", "one.####.exr"}).status, 0);
    std::set<int> seen;
    for (int i = 1; i <= 3; ++i) {
        const std::string out = "t" + std::to_string(i) + ".####.exr";
        Result r = comp({"-e", "S", "S=s.####.exr", "--frames", "1-11", "--task", std::to_string(i) + "/3", "--chunk",
                         "2", "-o", out});
        ASSERT_EQ(r.status, 0) << r.err;
        for (int f : written(out)) {
            EXPECT_TRUE(seen.insert(f).second) << "frame " << f << " written by two tasks";
            EXPECT_EQ(comp::test::slurp(frame_file(out, f)), comp::test::slurp(frame_file("one.####.exr", f)));
        }
    }
    EXPECT_EQ(seen.size(), 11u);
    // Chunks of 2 go round the tasks: task 1 takes 1-2, 7-8; task 2 3-4, 9-10; task 3 5-6, 11.
    EXPECT_EQ(written("t2.####.exr"), (std::vector<int>{3, 4, 9, 10}));
    // Without --chunk each task takes one block: 4, 4 and 3 frames.
    ASSERT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-11", "--task", "3/3", "-o", "b.####.exr"}).status, 0);
    EXPECT_EQ(written("b.####.exr"), (std::vector<int>{9, 10, 11}));
    // More tasks than frames: a task with none says so and succeeds.
    Result idle = comp({"-e", "S", "S=s.####.exr", "--frames", "1-2", "--task", "4/4", "-o", "i.####.exr"});
    EXPECT_EQ(idle.status, 0);
    EXPECT_NE(idle.err.find("no frames for this task"), std::string::npos) << idle.err;
    for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0"})
        EXPECT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-2", "--task", bad, "-o", "i.####.exr"}).status, 2)
            << bad;
    EXPECT_EQ(comp({"-e", "S", "S=s.####.exr", "--frames", "1-2", "--chunk", "2", "-o", "i.####.exr"}).status, 2);
}

TEST_F(Sequence, ParallelFramesOfADissolveMatchSequentialBitForBit) {
    write_sequence("s.####.exr", 1, 48, 8);
    write_sequence("d.####.exr", 1, 48, 9);
    const std::vector<std::string> common{"-e", dissolve, "S=s.####.exr", "D=d.####.exr", "--frames", "1-48",
                                          "--data-type", "float", "--threads", "2"};
    auto with = [&](std::vector<std::string> extra) {
        std::vector<std::string> args = common;
        args.insert(args.end(), extra.begin(), extra.end());
        return comp(args);
    };
    ASSERT_EQ(with({"--parallel-frames", "1", "-o", "seq.####.exr"}).status, 0);
    Result par = with({"--parallel-frames", "2", "-v", "-o", "par.####.exr"});
    ASSERT_EQ(par.status, 0) << par.err;
    EXPECT_NE(par.err.find("frames: 2 at once, 1 threads each"), std::string::npos);
    // Each frame's -v lines stay together: as many "frame N:" headers as frames.
    std::size_t headers = 0;
    for (std::size_t at = 0; (at = par.err.find("\nframe ", at)) != std::string::npos; ++at) ++headers;
    EXPECT_EQ(headers + (par.err.rfind("frame ", 0) == 0 ? 1 : 0), 48u);
    expect_same_files("par.####.exr", "seq.####.exr", 1, 48);
    ASSERT_EQ(with({"-o", "auto.####.exr"}).status, 0);  // chosen by the rule
    expect_same_files("auto.####.exr", "seq.####.exr", 1, 48);
}

TEST_F(Sequence, ParallelFramesOfARenderAndCompositeMatchSequential) {
    const std::string scene = std::string(COMP_SOURCE_DIR) + "/examples/06-transition/transition.json";
    fs::copy_file(scene, path("shot.json"));
    // A plate sequence of 24 frames, then a rendered layer over it: PNG in, PNG out.
    ASSERT_EQ(comp({"-e", "dissolve(render(\"shot.json\", objects=[\"BackdropD\", \"Cone\"]), frame / 24)",
                    "--frames", "1-24", "-o", "plate.####.png"})
                  .status,
              0);
    const std::string over = "L = render(\"shot.json\", objects=[\"Sphere\"]); dissolve(L, (frame - 1) / 23) over P";
    ASSERT_EQ(comp({"-e", over, "P=plate.####.png", "--frames", "1-24", "--parallel-frames", "1", "-o", "seq.####.png"})
                  .status,
              0);
    Result par = comp({"-e", over, "P=plate.####.png", "--frames", "1-24", "--threads", "2", "--parallel-frames", "2",
                       "-o", "par.####.png"});
    ASSERT_EQ(par.status, 0) << par.err;
    expect_same_files("par.####.png", "seq.####.png", 1, 24);
}

TEST_F(Sequence, ParallelFramesNeverExceedWhatTheMemoryBudgetHolds) {
    write_sequence("s.####.exr", 1, 6, 10);
    // A budget that holds one frame of this size only: asking for 2 at once runs 1 and says so.
    Result r = comp({"-e", "S", "S=s.####.exr", "--frames", "1-6", "--parallel-frames", "2", "--threads", "2",
                     "--memory", "450K", "-o", "o.####.exr"});
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.err.find("--parallel-frames 2: running 1 at once"), std::string::npos) << r.err;
    EXPECT_EQ(written("o.####.exr").size(), 6u);
}

TEST_F(Sequence, AFailingFrameInParallelStopsTheRunAndLeavesNoPartialFile) {
    write_sequence("s.####.exr", 1, 12, 11);
    comp::test::write_text(path("s.0009.exr"), "not an EXR file at all");
    Result r = comp({"-e", "S", "S=s.####.exr", "--frames", "1-12", "--parallel-frames", "2", "--threads", "2", "-o",
                     "o.####.exr"});
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("s.0009.exr"), std::string::npos) << r.err;
    EXPECT_FALSE(exists("o.0009.exr"));
    for (const auto& entry : fs::directory_iterator(dir_))
        EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

}  // namespace

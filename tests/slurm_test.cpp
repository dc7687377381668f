// A sequence as a Slurm job array on a real single-node cluster (tests/slurm/cluster.sh
// starts munge, slurmctld and slurmd as root): scripts/comp-farm submits a 48-frame dissolve
// as 4 tasks; one task is killed mid-way and requeued; every frame must then equal the
// single-process run bit for bit, with no temporary left. Skipped, saying why, where Slurm
// is not installed or the test is not root. Every command runs under `timeout`, and the
// cluster stops at the end, on failure, and (by its watchdog) if this process is killed.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "comp/expr/script.h"
#include "comp/io.h"
#include "support/files.h"
#include "support/images.h"

namespace fs = std::filesystem;
using comp::test::quote;

namespace {

const std::string cluster_script = std::string(COMP_SOURCE_DIR) + "/tests/slurm/cluster.sh";
const std::string farm_script = std::string(COMP_SOURCE_DIR) + "/scripts/comp-farm";
constexpr int frames = 48, tasks = 4;

class Slurm : public ::testing::Test {
  protected:
    void SetUp() override {
        folder_.emplace("comp_slurm");
        dir_ = folder_->path();
        const int status = sh("timeout 60 " + quote(cluster_script) + " start " + quote(file("cluster")) + " " +
                              std::to_string(getpid()));
        if (status == 77) GTEST_SKIP() << "no Slurm cluster here: " << comp::test::slurp(dir_ / "sh.log");
        ASSERT_EQ(status, 0) << "the cluster did not start:\n" << comp::test::slurp(dir_ / "sh.log");
        started_ = true;
    }
    void TearDown() override {
        if (started_ && HasFailure() && sh("timeout 20 " + quote(cluster_script) + " logs " + quote(file("cluster"))) == 0)
            std::cerr << "The cluster's logs (kept in " << file("cluster/log") << "):\n" << out();
        if (started_) sh("timeout 60 " + quote(cluster_script) + " stop " + quote(file("cluster")));
        if (HasFailure()) folder_->keep();
    }

    std::string file(const std::string& name) const { return (dir_ / name).string(); }
    // A command line with the cluster's SLURM_CONF, its output in sh.log; the exit status.
    int sh(const std::string& command) {
        return comp::test::run("cd " + quote(dir_.string()) + " && export SLURM_CONF=" + quote(file("cluster/slurm.conf")) +
                                   " PATH=\"$PATH:/usr/sbin\" && " + command,
                               dir_ / "sh.log");
    }
    std::string out() const { return comp::test::slurp(dir_ / "sh.log"); }
    // What `command` prints, trailing newline removed ("" when it fails).
    std::string ask(const std::string& command) {
        if (sh("timeout 20 " + command) != 0) return "";
        std::string s = out();
        while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
        return s;
    }
    // Polls `done` every 0.1 s for at most `seconds`.
    template <class F>
    bool wait_for(F done, double seconds) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        while (std::chrono::steady_clock::now() < end) {
            if (done()) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return false;
    }
    // Sleeps until the wall clock (the one Slurm stamps credentials with) is in its next second.
    static void wait_for_next_second() {
        const auto now = std::chrono::system_clock::now();
        std::this_thread::sleep_until(std::chrono::floor<std::chrono::seconds>(now) + std::chrono::seconds(1));
    }
    std::string frame_file(const std::string& pattern, int f) const { return file(comp::expr::expand_frame(pattern, f)); }

    // Submits `comp args -o out` through scripts/comp-farm as 4 tasks (more arguments for
    // comp-farm in `farm`); the job id, "" (with a failure) when it could not.
    std::string submit(const std::string& farm, const std::string& args, const std::string& out) {
        EXPECT_EQ(sh("timeout 30 " + quote(farm_script) + " --tasks " + std::to_string(tasks) + " " + farm +
                     " --logs logs --comp " + quote(COMP_EXE) + " -- " + args + " -o " + out),
                  0)
            << this->out();
        std::string job = this->out();  // sbatch --parsable: the job id
        while (!job.empty() && job.back() == '\n') job.pop_back();
        return job.substr(job.rfind('\n') + 1);
    }
    // Whether every task of `job` left the queue within `seconds`.
    bool finished(const std::string& job, double seconds) {
        return wait_for([&] { return sh("timeout 20 squeue -h -j " + job + " -o %i") == 0 && out().empty(); }, seconds);
    }
    // Frames first..last of pattern a have the bytes of those of b, and no temporary is left.
    void expect_same_frames(const std::string& a, const std::string& b, int first, int last) {
        for (int f = first; f <= last; ++f) {
            const std::string x = comp::test::slurp(frame_file(a, f));
            EXPECT_FALSE(x.empty()) << "frame " << f << " is missing";
            EXPECT_TRUE(x == comp::test::slurp(frame_file(b, f))) << "frame " << f << " differs";
        }
        for (const auto& entry : fs::directory_iterator(dir_))
            EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    }

    std::optional<comp::test::TempDir> folder_;
    fs::path dir_;
    bool started_ = false;
};

TEST_F(Slurm, AnArrayOfFourTasksWithOneKilledAndRequeuedMatchesOneProcessBitForBit) {
    // A dissolve between two 960 x 540 shots of noise: each frame is a PNG of noise, slow
    // enough to write (about 0.1 s of CPU) that a task of 12 frames is still running when it
    // is killed after its first frame, even on an idle machine (at 480 x 270, 0.3 s a task,
    // it could finish first).
    std::mt19937 rng{14};
    for (const char* shot : {"s.png", "d.png"})
        comp::write(comp::test::random_image(rng, {0, 0, 960, 540}, {0, 0, 960, 540}), file(shot));
    const std::string script = "t = (frame - 1) / 47; dissolve(S, t) plus dissolve(D, 1 - t)";
    const std::string args = "-e " + quote(script) + " S=s.png D=d.png --frames 1-48";
    ASSERT_EQ(sh("timeout 120 " + quote(COMP_EXE) + " " + args + " --threads 2 -o one.####.png"), 0) << out();

    // Chunks of 3 round the tasks: task 2 writes frames 4-6, 16-18, 28-30 and 40-42.
    const std::string job = submit("--chunk 3 --cpus 1", args, "farm.####.png");
    ASSERT_FALSE(job.empty());
    const std::string task2 = job + "_2";
    auto state = [&](const std::string& id) { return ask("squeue -h -j " + id + " -o %T"); };
    ASSERT_TRUE(wait_for([&] { return state(task2) == "RUNNING" && fs::exists(frame_file("farm.####.png", 4)); }, 60))
        << "task 2 did not start writing: " << state(task2);
    ASSERT_EQ(sh("timeout 20 scancel --signal=KILL --full " + task2), 0) << out();
    // Killed, the task leaves the queue (once Slurm has finished killing it: COMPLETING).
    ASSERT_TRUE(wait_for([&] { return state(task2).empty() && sh("timeout 20 squeue -h >/dev/null") == 0; }, 30))
        << state(task2);
    int written_before_requeue = 0;
    for (int f : {4, 5, 6, 16, 17, 18, 28, 29, 30, 40, 41, 42}) written_before_requeue += fs::exists(frame_file("farm.####.png", f));
    EXPECT_LT(written_before_requeue, 12) << "task 2 finished before it was killed: the kill was not mid-way";
    // A killed or preempted task comes back: requeued, and started now rather than after
    // Slurm's requeue delay. That delay is what keeps a requeued task clear of the killed
    // one's revoked credential: slurmd stamps the revocation with the kill's second and
    // refuses a launch whose credential is not of a later second ("Job N already killed, do
    // not launch batch job"; slurmctld then fails the task, exit code 1, before anything runs).
    // The kill is over by now, so once the clock is in the next second no launch can be refused.
    wait_for_next_second();
    ASSERT_TRUE(wait_for([&] { return sh("timeout 20 scontrol requeue " + task2) == 0; }, 20)) << out();
    ASSERT_EQ(sh("timeout 20 scontrol update JobId=" + task2 + " StartTime=now"), 0) << out();
    ASSERT_TRUE(finished(job, 120))
        << "the array did not finish: " << ask("squeue -j " + job);

    const std::string details = ask("scontrol show job " + job);
    EXPECT_EQ(details.find("JobState=FAILED"), std::string::npos) << details;
    EXPECT_NE(details.find("Restarts=1"), std::string::npos) << "task 2 was not requeued:\n" << details;
    const std::string log2 = comp::test::slurp(file("logs/comp-" + job + "_2.out"));
    if (written_before_requeue > 0) {
        EXPECT_NE(log2.find("--resume: frames"), std::string::npos) << "the requeued task redid written frames:\n" << log2;
    }
    expect_same_frames("farm.####.png", "one.####.png", 1, frames);
}

TEST_F(Slurm, ARenderAndCompositeSequenceAsAnArrayMatchesOneProcessAndParallelFrames) {
    const std::string scene = std::string(COMP_SOURCE_DIR) + "/examples/06-transition/transition.json";
    fs::copy_file(scene, file("shot.json"));
    ASSERT_EQ(sh("timeout 120 " + quote(COMP_EXE) + " -e " +
                 quote("dissolve(render(\"shot.json\", objects=[\"BackdropD\", \"Cone\"]), frame / 24)") +
                 " --frames 1-24 -o plate.####.png"),
              0)
        << out();
    const std::string args = "-e " + quote("L = render(\"shot.json\", objects=[\"Sphere\"]); dissolve(L, (frame - 1) / 23) over P") +
                             " P=plate.####.png --frames 1-24";
    ASSERT_EQ(sh("timeout 120 " + quote(COMP_EXE) + " " + args + " --parallel-frames 1 -o one.####.png"), 0) << out();
    ASSERT_EQ(sh("timeout 120 " + quote(COMP_EXE) + " " + args + " --threads 2 --parallel-frames 2 -o par.####.png"), 0)
        << out();
    const std::string job = submit("--cpus 1", args, "farm.####.png");
    ASSERT_FALSE(job.empty());
    ASSERT_TRUE(finished(job, 120)) << "the array did not finish";
    const std::string details = ask("scontrol show job " + job);
    EXPECT_EQ(details.find("JobState=FAILED"), std::string::npos) << details;
    expect_same_frames("farm.####.png", "one.####.png", 1, 24);
    expect_same_frames("par.####.png", "one.####.png", 1, 24);
}

}  // namespace

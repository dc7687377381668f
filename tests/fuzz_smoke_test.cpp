// A short run of every libFuzzer target under ASan + UBSan (tests/fuzz/smoke.sh): the
// hostile-input rule "no crash on any bytes" checked on every CI run, not only in the long
// runs recorded in tests/fuzz/README.md. The fuzz targets need clang; the script builds
// them in a clang build of its own under this build's folder (kept between runs, so a
// rerun only rebuilds what changed) and reports "skipped" when clang or libFuzzer is absent.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "support/files.h"

namespace {

constexpr int kSkipped = 77;  // tests/fuzz/smoke.sh: clang++ or its libFuzzer runtime missing

TEST(FuzzSmoke, EveryTargetRunsWithoutACrashUnderSanitizers) {
    const std::string work = std::string(COMP_BINARY_DIR) + "/fuzz-smoke";
    const std::string log = work + ".log";
    const int status = comp::test::run("mkdir -p " + comp::test::quote(work) + " && " +
                                           comp::test::quote(std::string(COMP_SOURCE_DIR) + "/tests/fuzz/smoke.sh") + " " +
                                           comp::test::quote(COMP_SOURCE_DIR) + " " + comp::test::quote(work) + " 15",
                                       log);
    const std::string output = comp::test::slurp(log);
    if (status == kSkipped) GTEST_SKIP() << output;
    std::printf("%s", output.c_str());
    EXPECT_EQ(status, 0) << output;
}

}  // namespace

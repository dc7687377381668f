// The command's options about itself and its exit statuses: --version (and the library's
// comp::version() and version macros), did-you-mean for a misspelt option, one exit status
// per cause as docs/cli.md's table says (a bad option value is a usage error found before
// anything is written, named by the target, never by a temporary), the man page and bash
// completion generated from --help.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "comp/io.h"
#include "comp/version.h"
#include "support/files.h"

namespace fs = std::filesystem;

namespace {

using comp::test::run_comp;
using comp::test::slurp;

const fs::path kSource = COMP_SOURCE_DIR;
const fs::path kBinary = COMP_BINARY_DIR;

class CliOptions : public ::testing::Test {
  protected:
    comp::test::TempDir dir{"comp_cli_options"};
    void SetUp() override {
        comp::Image im(comp::Box{0, 0, 4, 2}, comp::Box{0, 0, 4, 2});
        im.set(1, 1, {0.5f, 0.25f, 0.f, 0.5f});
        comp::write(im, dir.file("a.exr"));
    }
    void TearDown() override {
        if (HasFailure()) dir.keep();
    }
    comp::test::CommandResult comp(const std::vector<std::string>& args) { return run_comp(args, dir.path()); }
};

TEST(Version, MacrosLibraryAndProjectAgree) {
    const std::string text = slurp(kSource / "CMakeLists.txt");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(project\(comp VERSION ([0-9]+)\.([0-9]+)\.([0-9]+))")));
    EXPECT_EQ(COMP_VERSION_MAJOR, std::stoi(m[1]));
    EXPECT_EQ(COMP_VERSION_MINOR, std::stoi(m[2]));
    EXPECT_EQ(COMP_VERSION_PATCH, std::stoi(m[3]));
    EXPECT_EQ(std::string(COMP_VERSION_STRING), m[1].str() + "." + m[2].str() + "." + m[3].str());
    EXPECT_EQ(std::string(comp::version()), COMP_VERSION_STRING);
    static_assert(COMP_VERSION == COMP_MAKE_VERSION(COMP_VERSION_MAJOR, COMP_VERSION_MINOR, COMP_VERSION_PATCH));
    static_assert(COMP_MAKE_VERSION(0, 10, 0) > COMP_MAKE_VERSION(0, 9, 99));
}

TEST_F(CliOptions, VersionPrintsTheLibrarysVersion) {
    auto r = comp({"--version"});
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(r.out, std::string("comp ") + comp::version() + "\n");
}

TEST_F(CliOptions, AMisspeltOptionSuggestsTheOptionMeant) {
    auto r = comp({"-e", "A", "A=a.exr", "--outptu", "out.exr"});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("unknown option '--outptu' (did you mean '--output'?)"), std::string::npos) << r.err;
    r = comp({"-e", "A", "A=a.exr", "-o", "out.exr", "--data-typ=half"});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("unknown option '--data-typ' (did you mean '--data-type'?)"), std::string::npos) << r.err;
    r = comp({"-e", "A", "A=a.exr", "-o", "out.exr", "--zzzzzzzzzz"});
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("unknown option '--zzzzzzzzzz'\n"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out.exr"));
}

struct Cause {
    const char* what;
    std::vector<std::string> args;
    int status;
    const char* message;  // part of stderr
};

// docs/cli.md's table, one row per cause. Usage errors (2) are found before anything is
// rendered, so none of them writes a file.
const std::vector<Cause>& causes() {
    static const std::vector<Cause> c = {
        {"unknown compression", {"--compression", "bogus", "-o", "out.exr"}, 2, "out.exr: unknown EXR compression 'bogus'"},
        {"unknown data type", {"--data-type", "int7", "-o", "out.exr"}, 2, "--data-type"},
        {"a data type the format cannot store", {"--data-type", "float", "-o", "out.png"}, 2, "out.png: .png files store integers"},
        {"a data type EXR cannot store", {"--data-type", "uint8", "-o", "out.exr"}, 2, "EXR stores half or float"},
        {"unknown output colour space", {"--output-colorspace", "bogus", "-o", "out.exr"}, 2, "unknown colour space 'bogus'"},
        {"unknown input colour space", {"--colorspace", "A=bogus", "-o", "out.exr"}, 2, "unknown colour space 'bogus'"},
        {"unknown output format", {"-o", "out.bogus"}, 2, "unknown image format for extension '.bogus'"},
        {"no extension", {"-o", "out"}, 2, "no file extension"},
        {"a --save file of no format", {"--save", "A=s.bogus", "-o", "out.exr"}, 2, "s.bogus: unknown image format"},
        {"a compression level out of range", {"--compression", "zip:99", "-o", "out.exr"}, 2, "level '99' is not an integer"},
        {"negative --threads", {"--threads", "-1", "-o", "out.exr"}, 2, "--threads: -1 is out of range: expected 0 to 1024"},
        {"--threads not a number", {"--threads", "many", "-o", "out.exr"}, 2, "'many' is not a number"},
        {"no -o", {}, 2, "no output"},
        {"the output's folder is missing", {"-o", "nowhere/out.exr"}, 1, "folder 'nowhere' does not exist"},
    };
    return c;
}

TEST_F(CliOptions, EveryCauseHasTheExitStatusTheTableGives) {
    for (const Cause& c : causes()) {
        std::vector<std::string> args = {"-e", "A", "A=a.exr"};
        args.insert(args.end(), c.args.begin(), c.args.end());
        const auto r = comp(args);
        EXPECT_EQ(r.status, c.status) << c.what << "\n" << r.err;
        EXPECT_NE(r.err.find(c.message), std::string::npos) << c.what << "\n" << r.err;
        EXPECT_EQ(r.err.find(".tmp"), std::string::npos) << c.what << ": names a temporary\n" << r.err;
        for (const auto& entry : fs::directory_iterator(dir.path()))
            EXPECT_TRUE(entry.path().filename() == "a.exr" || entry.path().extension() == ".txt")
                << c.what << " wrote " << entry.path();
    }
    // Script errors and missing files, for completeness of the table.
    EXPECT_EQ(comp({"-e", "A over", "A=a.exr", "-o", "out.exr"}).status, 2);
    EXPECT_EQ(comp({"-e", "A", "A=missing.exr", "-o", "out.exr"}).status, 1);
    EXPECT_EQ(comp({"missing.comp", "-o", "out.exr"}).status, 1);
    // --check finds a bad option value too.
    EXPECT_EQ(comp({"--check", "-e", "A", "A=a.exr", "--compression", "bogus", "-o", "out.exr"}).status, 2);
}

TEST_F(CliOptions, StandardInputAndOutputStandForFiles) {
    comp::Image im(comp::Box{0, 0, 3, 1}, comp::Box{0, 0, 3, 1});
    im.set(0, 0, {0.5f, 0.25f, 0.f, 0.5f});
    im.set(2, 0, {0.f, 0.f, 1.f, 1.f});
    comp::write(im, dir.file("in.png"));
    const std::string exe = comp::test::quote(COMP_EXE);
    // In a subshell, so the command's own redirections win over run()'s.
    auto sh = [&](const std::string& cmd) {
        return comp::test::run("(cd " + comp::test::quote(dir.path().string()) + " && " + cmd + ")", dir.path() / "sh.txt");
    };
    // PNG through both streams: the same bytes as the file itself would give.
    ASSERT_EQ(sh(exe + " -e A A=- -o png:- < in.png > piped.png"), 0) << slurp(dir.path() / "sh.txt");
    ASSERT_EQ(sh(exe + " -e A A=in.png -o direct.png"), 0) << slurp(dir.path() / "sh.txt");
    EXPECT_EQ(slurp(dir.path() / "piped.png"), slurp(dir.path() / "direct.png"));
    // EXR out to a pipe, and an EXR in from one (format from its magic number).
    ASSERT_EQ(sh(exe + " -e A A=- -o exr:- --data-type float < in.png | " + exe + " -e 'A over A' A=- -o twice.exr"), 0)
        << slurp(dir.path() / "sh.txt");
    EXPECT_EQ(comp::read(dir.file("twice.exr")).at(2, 0), (comp::Pixel{0.f, 0.f, 1.f, 1.f}));
    // No format for stdout, nothing on stdin, two inputs from stdin: said, and exit status.
    EXPECT_EQ(sh(exe + " -e A A=in.png -o - 2> err.txt"), 2);
    EXPECT_NE(slurp(dir.path() / "err.txt").find("-o png:- or -o exr:-"), std::string::npos);
    EXPECT_EQ(sh(exe + " -e A A=- -o x.png < /dev/null 2> err.txt"), 1);
    EXPECT_NE(slurp(dir.path() / "err.txt").find("standard input: is empty"), std::string::npos);
    EXPECT_EQ(sh(exe + " -e 'A over B' A=- B=- -o x.png < in.png 2> err.txt"), 2);
    EXPECT_NE(slurp(dir.path() / "err.txt").find("only one input"), std::string::npos);
}

TEST_F(CliOptions, TheManPageIsTheHelpAndIsBuilt) {
    const auto help = comp({"--help"}), man = comp({"--man"});
    ASSERT_EQ(man.status, 0);
    EXPECT_EQ(man.out.rfind(".TH COMP 1", 0), 0u) << man.out.substr(0, 200);
    // Every line of --help is in the page, with roff's minus signs.
    std::istringstream lines(help.out);
    for (std::string line; std::getline(lines, line);) {
        std::string escaped;
        for (char c : line) escaped += c == '\\' ? std::string("\\e") : c == '-' ? std::string("\\-") : std::string(1, c);
        EXPECT_NE(man.out.find(escaped), std::string::npos) << line;
    }
    EXPECT_EQ(slurp(kBinary / "cli" / "comp.1"), man.out) << "the build's comp.1 is not what comp --man prints";
}

TEST_F(CliOptions, BashCompletionCompletesOptions) {
    const fs::path script = kBinary / "cli" / "comp.bash";
    ASSERT_TRUE(fs::exists(script));
    const std::string cmd = "bash -c " + comp::test::quote("source " + comp::test::quote(script.string()) +
                                                           "; COMP_WORDS=(comp --outp); COMP_CWORD=1; _comp; "
                                                           "echo \"${COMPREPLY[*]}\"");
    ASSERT_EQ(comp::test::run(cmd, dir.path() / "bash.txt"), 0) << slurp(dir.path() / "bash.txt");
    EXPECT_EQ(slurp(dir.path() / "bash.txt"), "--output --output-colorspace\n");
}

}  // namespace

// Files in tests (files.h).
#include "support/files.h"

#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

namespace fs = std::filesystem;

namespace comp::test {

std::string slurp(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

TempDir::TempDir(const std::string& prefix) {
    std::string name = (fs::temp_directory_path() / (prefix + "-XXXXXX")).string();
    if (!::mkdtemp(name.data()))
        throw fs::filesystem_error("cannot make a temporary folder", name,
                                   std::error_code(errno, std::generic_category()));
    path_ = name;
}

TempDir::~TempDir() {
    std::error_code ignored;  // a folder that cannot be removed must not fail the test
    if (!keep_) fs::remove_all(path_, ignored);
}

std::string quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

namespace {

int exit_status(int raw) { return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1; }

}  // namespace

int run(const std::string& command, const fs::path& log) {
    return exit_status(std::system((command + " >" + quote(log.string()) + " 2>&1").c_str()));
}

CommandResult run_comp(const std::vector<std::string>& args, const fs::path& dir) {
    std::string cmd = "cd " + quote(dir.string()) + " && " + quote(COMP_EXE);
    for (const auto& a : args) cmd += " " + quote(a);
    cmd += " >" + quote((dir / "stdout.txt").string()) + " 2>" + quote((dir / "stderr.txt").string());
    CommandResult r;
    r.status = exit_status(std::system(cmd.c_str()));
    r.out = slurp(dir / "stdout.txt");
    r.err = slurp(dir / "stderr.txt");
    return r;
}

}  // namespace comp::test

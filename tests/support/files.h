// Files in tests: reading and writing whole files, temporary folders, and running commands
// (the `comp` program among them) with their output kept.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace comp::test {

// The file's bytes; "" when it cannot be read.
std::string slurp(const std::filesystem::path& path);
// Writes `text` as the whole file, replacing what was there.
void write_text(const std::filesystem::path& path, const std::string& text);

// A fresh, empty folder in the system's temporary folder, named `prefix` plus a unique
// suffix; removed with all it holds when the TempDir goes, unless keep() was called (to
// leave a failed test's files for a look). Throws std::filesystem::filesystem_error when
// the folder cannot be made.
class TempDir {
  public:
    explicit TempDir(const std::string& prefix);
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    void keep() { keep_ = true; }

  private:
    std::filesystem::path path_;
    bool keep_ = false;
};

// `s` in single quotes for /bin/sh: it's -> 'it'\''s'.
std::string quote(const std::string& s);

// Runs a /bin/sh command line with its stdout and stderr in `log`; its exit status, or -1
// when it did not exit (it died of a signal).
int run(const std::string& command, const std::filesystem::path& log);

struct CommandResult {
    int status = -1;  // the exit status; -1 when it did not exit
    std::string out, err;
};

// Runs the `comp` program this build made (COMP_EXE) with `args` (each quoted) in folder
// `dir`. Its stdout and stderr are kept in dir/stdout.txt and dir/stderr.txt, and returned.
CommandResult run_comp(const std::vector<std::string>& args, const std::filesystem::path& dir);

}  // namespace comp::test

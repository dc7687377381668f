// comp — standard input and output as image files: `NAME=-` (or `NAME=png:-`) reads the
// input from stdin, `-o png:-` / `-o exr:-` writes the result to stdout. Every reader and
// writer takes a named file (EXR's and PNG's readers seek), so each stream stands behind a
// temporary file in a private folder of $TMPDIR, removed when the StdioFiles goes.
#pragma once

#include <string>

namespace comp::cli {

class StdioFiles {
  public:
    StdioFiles() = default;
    StdioFiles(const StdioFiles&) = delete;
    StdioFiles& operator=(const StdioFiles&) = delete;
    ~StdioFiles();

    // `file` unchanged, or for "-" / "FMT:-" a temporary holding all of stdin (its format
    // from its first bytes, or FMT). Throws comp::Error when stdin is a terminal, or for a
    // second input from stdin.
    std::string input(const std::string& file);
    // `file` unchanged, or for "FMT:-" the temporary the result is written to; send() then
    // copies it to stdout. Throws comp::OptionError for "-" without a format, or for several frames.
    std::string output(const std::string& file, bool several_frames);
    // Copies the output's temporary to stdout, if there is one.
    void send();

  private:
    std::string folder();  // made on first use
    std::string folder_, input_, output_;
};

}  // namespace comp::cli

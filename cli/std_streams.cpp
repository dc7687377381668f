// comp — standard input and output behind temporary files (std_streams.h).
#include "std_streams.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <vector>

#include "comp/error.h"

namespace comp::cli {
namespace {

namespace fs = std::filesystem;

// "png:-" -> "png"; "-" -> ""; anything else is a file name: npos.
std::string::size_type stream_format_end(const std::string& file) {
    if (file == "-") return 0;
    const auto colon = file.find(':');
    return colon != std::string::npos && colon > 0 && file.compare(colon, std::string::npos, ":-") == 0
               ? colon
               : std::string::npos;
}

// The extension readers know the data by: PNG, EXR, JPEG and TIFF by their magic numbers.
std::string sniff_extension(const std::string& head) {
    auto starts = [&](const char* magic, std::size_t n) { return head.size() >= n && head.compare(0, n, magic, n) == 0; };
    if (starts("\x89PNG", 4)) return "png";
    if (starts("\x76\x2f\x31\x01", 4)) return "exr";
    if (starts("\xff\xd8\xff", 3)) return "jpg";
    if (starts("II*\0", 4) || starts("MM\0*", 4)) return "tif";
    return "";
}

}  // namespace

StdioFiles::~StdioFiles() {
    std::error_code ec;
    if (!folder_.empty()) fs::remove_all(folder_, ec);
}

std::string StdioFiles::folder() {
    if (folder_.empty()) {
        const char* tmp = std::getenv("TMPDIR");
        std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/comp-stdio-XXXXXX";
        if (!mkdtemp(tmpl.data())) throw Error("cannot make a temporary folder for standard input/output in " + tmpl);
        folder_ = tmpl;
    }
    return folder_;
}

std::string StdioFiles::input(const std::string& file) {
    const auto end = stream_format_end(file);
    if (end == std::string::npos) return file;
    if (!input_.empty()) throw OptionError(file, "only one input can come from standard input");
    if (isatty(0)) throw IoError("standard input", "is a terminal, not an image file (redirect a file to it)");
    std::string data((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
    if (data.empty()) throw IoError("standard input", "is empty");
    std::string ext = end > 0 ? file.substr(0, end) : sniff_extension(data.substr(0, 4));
    if (ext.empty()) throw IoError("standard input", "not a PNG, EXR, JPEG or TIFF file (name the format: NAME=FMT:-)");
    input_ = folder() + "/stdin." + ext;
    std::ofstream(input_, std::ios::binary) << data;
    return input_;
}

std::string StdioFiles::output(const std::string& file, bool several_frames) {
    const auto end = stream_format_end(file);
    if (end == std::string::npos) return file;
    if (end == 0) throw OptionError("-", "standard output needs a format: -o png:- or -o exr:-");
    if (several_frames) throw OptionError(file, "one frame at most can go to standard output");
    output_ = folder() + "/stdout." + file.substr(0, end);
    return output_;
}

void StdioFiles::send() {
    if (output_.empty()) return;
    std::ifstream in(output_, std::ios::binary);
    std::cout << in.rdbuf();
    std::cout.flush();
    if (!std::cout) throw IoError("standard output", "write failed");
}

}  // namespace comp::cli

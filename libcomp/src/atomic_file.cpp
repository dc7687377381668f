// comp — atomic output files: a temporary beside the target, renamed on success, removed
// on failure (atomic_file.h).
#include "atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "comp/error.h"

namespace comp::detail {
namespace {

namespace fs = std::filesystem;

// The process umask, read without changing it (umask() can only be read by setting it,
// which would race with other threads creating files).
mode_t current_umask() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("Umask:", 0) == 0) return mode_t(std::stoul(line.substr(6), nullptr, 8));
    return 022;
}

// A temporary file beside `target`, same extension so writers choose the same format.
// Created (so the name is ours) with the mode a new file would get under the umask.
std::string make_temp(const std::string& target) {
    fs::path t(target);
    fs::path dir = t.parent_path().empty() ? fs::path(".") : t.parent_path();
    std::string ext = t.extension().string();
    std::string leaf = ".";
    leaf.append(t.stem().string()).append(".tmp-XXXXXX").append(ext);
    std::string name = (dir / leaf).string();
    std::vector<char> tmpl(name.begin(), name.end());
    tmpl.push_back('\0');
    int fd = mkstemps(tmpl.data(), int(ext.size()));
    if (fd < 0) throw IoError(target, "cannot create a file in folder '" + dir.string() + "': " + std::strerror(errno));
    fchmod(fd, 0666 & ~current_umask());
    close(fd);
    return std::string(tmpl.data());
}

}  // namespace

AtomicFile::AtomicFile(std::string target) : target_(std::move(target)), temporary_(make_temp(target_)) {}

AtomicFile::~AtomicFile() {
    if (!committed_) std::remove(temporary_.c_str());
}

void AtomicFile::commit() {
    if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
        throw IoError(target_, std::string("cannot replace the file: ") + std::strerror(errno));
    committed_ = true;
}

}  // namespace comp::detail

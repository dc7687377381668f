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
// Created (so the name is ours) with the mode a new file would get under the umask; the
// descriptor is returned open.
int make_temp(const std::string& target, std::string& name_out) {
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
    name_out = tmpl.data();
    return fd;
}

// errno after a failed call, never 0 (some stdio failures leave it unset).
int failure() { return errno ? errno : EIO; }

}  // namespace

AtomicFile::AtomicFile(std::string target) : target_(std::move(target)) {
    const int fd = make_temp(target_, temporary_);
    stream_ = fdopen(fd, "w+b");
    if (!stream_) {
        const int e = errno;
        close(fd);
        std::remove(temporary_.c_str());
        throw IoError(target_, "cannot create a file in folder '" +
                                   fs::path(temporary_).parent_path().string() + "': " + std::strerror(e));
    }
}

AtomicFile::~AtomicFile() {
    if (stream_) std::fclose(stream_);
    if (!committed_) std::remove(temporary_.c_str());
}

// Moves the stream to `offset`, remembering a failure.
bool AtomicFile::reposition(std::uint64_t offset) {
    errno = 0;
    if (fseeko(stream_, off_t(offset), SEEK_SET) != 0) {
        error_ = failure();
        return false;
    }
    position_ = offset;
    return true;
}

// C streams need a seek between a read and a write that follows it, and the other way round.
bool AtomicFile::switch_direction(bool reading) {
    if (reading == reading_) return true;
    if (!reposition(position_)) return false;
    reading_ = reading;
    return true;
}

bool AtomicFile::write(const void* bytes, std::size_t size) {
    if (error_ || !stream_ || !switch_direction(false)) return false;
    errno = 0;
    if (std::fwrite(bytes, 1, size, stream_) != size) {
        error_ = failure();
        return false;
    }
    position_ += size;
    if (position_ > end_) end_ = position_;
    return true;
}

std::size_t AtomicFile::read(void* bytes, std::size_t size) {
    if (error_ || !stream_ || !switch_direction(true)) return 0;
    const std::size_t got = std::fread(bytes, 1, size, stream_);
    position_ += got;
    return got;
}

bool AtomicFile::seek(std::uint64_t offset) {
    if (error_ || !stream_) return false;
    return offset == position_ || reposition(offset);
}

// fclose flushes what stdio still buffers: the last failure a write can have.
void AtomicFile::close_stream() {
    if (!stream_) return;
    errno = 0;
    if (std::fclose(stream_) != 0 && !error_) error_ = failure();
    stream_ = nullptr;
}

void AtomicFile::commit() {
    close_stream();
    if (error_) throw IoError(target_, std::string("cannot write: ") + std::strerror(error_));
    if (std::rename(temporary_.c_str(), target_.c_str()) != 0)
        throw IoError(target_, std::string("cannot replace the file: ") + std::strerror(errno));
    committed_ = true;
}

}  // namespace comp::detail

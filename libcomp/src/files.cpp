// comp — reading input files whole (comp/files.h): refuse what is not a regular file before
// opening it, open without blocking, read no more than the file's size and the caller's limit.
#include "comp/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "comp/error.h"

namespace comp {

namespace {

std::string kind_of(mode_t mode) {
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "something else";
}

void require_regular(const std::string& path, const struct stat& st) {
    if (!S_ISREG(st.st_mode)) throw IoError(path, "is " + kind_of(st.st_mode) + ", not a regular file");
}

[[noreturn]] void fail_errno(const std::string& path, const char* verb, std::string_view what, int error) {
    throw IoError(path, std::string("cannot ") + verb + " the " + std::string(what) + ": " + std::strerror(error));
}

class File {
  public:
    explicit File(int fd) : fd_(fd) {}
    File(File&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    File& operator=(File&&) = delete;
    ~File() {
        if (fd_ >= 0) ::close(fd_);
    }
    int fd() const { return fd_; }

  private:
    int fd_;
};

// stat() first, so that a FIFO or a device is never opened at all; then open without
// blocking and check again what was opened, in case the path changed in between.
File open_regular(const std::string& path, std::string_view what, struct stat& st) {
    if (::stat(path.c_str(), &st) != 0) fail_errno(path, "open", what, errno);
    require_regular(path, st);
    int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) fail_errno(path, "open", what, errno);
    File file(fd);
    if (::fstat(fd, &st) != 0) fail_errno(path, "read", what, errno);
    require_regular(path, st);
    return file;
}

}  // namespace

void require_regular_file(const std::string& path, std::string_view what) {
    struct stat st{};
    open_regular(path, what, st);
}

std::string read_file(const std::string& path, std::size_t max_bytes, std::string_view what) {
    struct stat st{};
    File file = open_regular(path, what, st);
    const std::size_t size = std::size_t(st.st_size);
    if (size > max_bytes)
        throw IoError(path, "the " + std::string(what) + " is " + std::to_string(size) + " bytes, more than the limit of " +
                                std::to_string(max_bytes) + " bytes");
    std::string text(size, '\0');
    std::size_t got = 0;
    while (got < size) {
        ssize_t n = ::read(file.fd(), text.data() + got, size - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail_errno(path, "read", what, errno);
        if (n == 0) break;  // the file shrank while it was read
        got += std::size_t(n);
    }
    text.resize(got);
    return text;
}

}  // namespace comp

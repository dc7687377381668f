// comp — atomic output files (internal to libcomp).
//
// The one place that keeps comp's promise about outputs: no half-written file, and an
// existing file is never clobbered by a failed write. Every writer (write() for whole
// images, the EXR band sink, the OpenImageIO module) writes into an AtomicFile: a temporary
// beside the target, renamed over it by commit() once the writer has finished and every
// write has succeeded, and removed when the AtomicFile is destroyed without a commit (an
// exception, an abandoned sink). On SIGINT, SIGTERM or SIGHUP, install_signal_cleanup's
// handler (comp/io.h) removes every temporary still open.
//
// Writers write through write() and seek() rather than opening the temporary themselves,
// because the format libraries do not all report a failed write: libpng ignores it, libtiff
// and OpenEXR drop the errors of the bytes they flush while closing, libjpeg ends the
// process. The AtomicFile remembers the first failure (a full disk, a quota, the file size
// limit) and commit() refuses to publish the file after one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

namespace comp::detail {

class AtomicFile {
  public:
    // Creates the temporary beside `target` (same folder, so the rename cannot cross file
    // systems; same extension, so writers that choose a format by name choose the same one),
    // with the mode a new file would get under the umask. Throws IoError naming `target`
    // when the folder does not take a new file.
    explicit AtomicFile(std::string target);
    // Removes the temporary unless commit() succeeded.
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& target() const { return target_; }
    // The temporary's name, only for a writer that can write nowhere but to a named file
    // (an OpenImageIO format without I/O proxies); its writes go unchecked.
    const std::string& temporary() const { return temporary_; }

    // Writes `size` bytes at the current position, which moves past them. False once any
    // write or seek has failed (later writes are dropped); error() says why.
    bool write(const void* bytes, std::size_t size);
    // Reads up to `size` bytes back from the current position (libtiff rereads the
    // directories it wrote); returns how many it read, 0 after a failure.
    std::size_t read(void* bytes, std::size_t size);
    // Moves the position where the next write or read goes; false as for write().
    bool seek(std::uint64_t offset);
    std::uint64_t tell() const { return position_; }
    std::uint64_t size() const { return end_; }  // one past the last byte written
    int error() const { return error_; }         // errno of the first failure, 0 if none

    // Closes the temporary and renames it over the target. Throws IoError naming the target
    // (and the temporary is removed) when a write, the close or the rename failed.
    void commit();

  private:
    static constexpr std::size_t stdio_buffer_bytes = std::size_t(1) << 20;
    static constexpr std::uint64_t writeback_step = std::uint64_t(8) << 20;
    void close_stream();
    void start_writeback();
    bool reposition(std::uint64_t offset);
    bool switch_direction(bool reading);

    std::string target_, temporary_;
    std::unique_ptr<char[]> buffer_;  // stdio's buffer for stream_, which the destructor closes first
    std::FILE* stream_ = nullptr;
    std::uint64_t position_ = 0, end_ = 0;
    bool replacing_ = false;         // the target exists: its replacement's pages are written back early
    std::uint64_t written_back_ = 0;  // writeback started for the bytes before this
    int error_ = 0;
    int signal_slot_ = -1;  // where install_signal_cleanup's handler finds the temporary
    bool reading_ = false;  // the last stream operation was a read
    bool committed_ = false;
};

}  // namespace comp::detail

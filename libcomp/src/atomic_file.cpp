// comp — atomic output files: a temporary beside the target, renamed on success, removed
// on failure (atomic_file.h).
#include "atomic_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <vector>

#include "comp/error.h"
#include "comp/io.h"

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

// The temporaries' paths, for the signal handler (install_signal_cleanup). Fixed size and
// plain C strings, because a handler may only read memory that is never reallocated; a slot
// is published by setting `used` after its path is written, and released before the path
// may be overwritten. More temporaries open at once than slots are simply not cleaned up
// on a signal (comp opens one per output).
constexpr int signal_slots = 64;
struct SignalSlot {
    volatile std::sig_atomic_t used = 0;
    char path[PATH_MAX] = {};
};
SignalSlot signal_registry[signal_slots];
std::mutex registry_mutex;  // between threads registering; the handler never locks

// The slot now holding `path` (absolute, so a handler's unlink does not depend on the
// current folder), or -1 when it does not fit.
int register_temporary(const std::string& path) {
    std::error_code ec;
    const std::string abs = fs::absolute(path, ec).string();
    if (ec || abs.size() >= PATH_MAX) return -1;
    std::lock_guard lock(registry_mutex);
    for (int i = 0; i < signal_slots; ++i) {
        if (signal_registry[i].used) continue;
        std::memcpy(signal_registry[i].path, abs.c_str(), abs.size() + 1);
        std::atomic_signal_fence(std::memory_order_seq_cst);
        signal_registry[i].used = 1;
        return i;
    }
    return -1;
}

void unregister_temporary(int slot) {
    if (slot < 0) return;
    std::lock_guard lock(registry_mutex);
    signal_registry[slot].used = 0;
}

volatile std::sig_atomic_t cleaning_up = 0;

// Async-signal-safe: unlink(), signal() and raise() only.
extern "C" void remove_temporaries_and_reraise(int sig) {
    if (!cleaning_up) {
        cleaning_up = 1;
        for (SignalSlot& slot : signal_registry)
            if (slot.used) ::unlink(slot.path);
    }
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

// The longest file name most file systems take (NAME_MAX of ext4, XFS, tmpfs, ...).
constexpr std::size_t max_leaf = 255;

// The leaf of the temporary for a target whose stem and extension are these: hidden,
// ".<stem>.tmp-XXXXXX<ext>", with the stem shortened (at a UTF-8 character boundary) when
// the whole would pass max_leaf, so every legal target name has a temporary. mkstemps's
// random part keeps shortened names unique.
std::string temporary_leaf(std::string stem, const std::string& ext) {
    static constexpr std::string_view middle = ".tmp-XXXXXX";
    const std::size_t fixed = 1 + middle.size() + ext.size();
    const std::size_t room = fixed < max_leaf ? max_leaf - fixed : 0;
    if (stem.size() > room) {
        std::size_t cut = room;
        while (cut > 0 && (static_cast<unsigned char>(stem[cut]) & 0xC0) == 0x80) --cut;
        stem.resize(cut);
    }
    std::string leaf = ".";
    leaf.append(stem).append(middle).append(ext);
    return leaf;
}

// A temporary file beside `target`, same extension so writers choose the same format.
// Created (so the name is ours) with the mode a new file would get under the umask; the
// descriptor is returned open.
int make_temp(const std::string& target, std::string& name_out) {
    fs::path t(target);
    fs::path dir = t.parent_path().empty() ? fs::path(".") : t.parent_path();
    std::string ext = t.extension().string();
    const std::string leaf = temporary_leaf(t.stem().string(), ext);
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

// Blocks SIGINT, SIGTERM and SIGHUP in this thread while alive, so that a temporary is
// registered before a signal can end the process (one arriving between its creation and
// its registration would leave it behind); a blocked signal is delivered on unblocking.
class CleanupSignalsBlocked {
  public:
    CleanupSignalsBlocked() {
        sigset_t set;
        sigemptyset(&set);
        for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&set, sig);
        pthread_sigmask(SIG_BLOCK, &set, &old_);
    }
    ~CleanupSignalsBlocked() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

  private:
    sigset_t old_;
};

int make_registered_temp(const std::string& target, std::string& name_out, int& slot_out) {
    CleanupSignalsBlocked blocked;
    const int fd = make_temp(target, name_out);
    slot_out = register_temporary(name_out);
    return fd;
}

}  // namespace

AtomicFile::AtomicFile(std::string target) : target_(std::move(target)) {
    const int fd = make_registered_temp(target_, temporary_, signal_slot_);
    stream_ = fdopen(fd, "w+b");
    if (!stream_) {
        const int e = errno;
        close(fd);
        std::remove(temporary_.c_str());
        unregister_temporary(signal_slot_);
        throw IoError(target_, "cannot create a file in folder '" +
                                   fs::path(temporary_).parent_path().string() + "': " + std::strerror(e));
    }
    // EXR writers hand stdio a small chunk leader and then a line's bytes, chunk after chunk:
    // with stdio's 4 KiB buffer each line is its own write(2), 4,300 of them for a 4K float frame.
    // A 1 MiB buffer gathers them into 1 MiB writes (a syscall costs more than the copy here).
    // glibc ignores the size unless it is given the buffer.
    buffer_.reset(new char[stdio_buffer_bytes]);  // not zeroed: a small file touches only its pages
    setvbuf(stream_, buffer_.get(), _IOFBF, stdio_buffer_bytes);
    std::error_code ec;
    replacing_ = fs::is_regular_file(target_, ec);
}

AtomicFile::~AtomicFile() {
    if (stream_) std::fclose(stream_);
    // Removed before it leaves the registry: a signal in between finds no file, harmlessly.
    if (!committed_) std::remove(temporary_.c_str());
    unregister_temporary(signal_slot_);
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
    if (replacing_ && position_ >= written_back_ + writeback_step) start_writeback();
    return true;
}

// Replacing a file by rename makes ext4 (auto_da_alloc) write the new file's dirty pages out
// before the rename returns: for a 132 MB EXR, 50-70 ms at the very end of the run, with
// nothing beside it. Started every 8 MiB as the file is written, that writeback runs beside
// the compositing instead, and the rename finds little left to do (28 ms). Only when
// replacing: a new file's pages are written back by the kernel after comp has exited.
void AtomicFile::start_writeback() {
#if defined(__linux__) && defined(SYNC_FILE_RANGE_WRITE)
    // From a little before the last start: stdio may have held those bytes back then.
    const std::uint64_t from = written_back_ > stdio_buffer_bytes ? written_back_ - stdio_buffer_bytes : 0;
    sync_file_range(fileno(stream_), off_t(from), off_t(position_ - from), SYNC_FILE_RANGE_WRITE);  // advice only
#endif
    written_back_ = position_;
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

namespace comp {

void install_signal_cleanup() {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction old{};
        if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // nohup: stay ignored
        struct sigaction act{};
        act.sa_handler = &detail::remove_temporaries_and_reraise;
        sigemptyset(&act.sa_mask);
        sigaction(sig, &act, nullptr);
    }
}

}  // namespace comp

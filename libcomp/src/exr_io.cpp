// comp — the fast OpenEXR path: OpenEXRCore chunk decoding for reading, OpenEXR's
// FrameBuffer API for writing (ZIP and ZIPS: the same FrameBuffers, encoded by OpenEXRCore
// with libdeflate, exr_write_zip.h), both straight to/from the Image's interleaved buffer.
#include "exr_io.h"
#include "exr_write_zip.h"
#include "exr_core_error.h"
#include "exr_zip.h"
#include "exr_stream.h"

#include <ImfChannelList.h>
#include <ImfCompression.h>
#include <ImfFrameBuffer.h>
#include <IexThrowErrnoExc.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfOutputFile.h>
#include <ImfThreading.h>
#include <Imath/half.h>
#include <openexr.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "comp/error.h"
#include "comp/limits.h"
#include "exr_fallback.h"
#include "exr_layers.h"
#include "exr_other_channels.h"
#include "metadata.h"
#include "pages.h"

namespace comp::exr {
namespace {

// The context, finished on every path out.
struct Context {
    exr_context_t ctx = nullptr;
    ~Context() {
        if (ctx) exr_finish(&ctx);
    }
};

// The fast reader's file access, in place of OpenEXRCore's own: a read window per thread.
// OpenEXRCore reads each chunk with two pread(2)s, its 8-byte leader and then its bytes: 34,600
// syscalls for the 8 x 4K uncompressed chain, each costing more on a virtual machine than the
// copy it makes. Here a small read (a leader, the header, the offset table) is served from the
// thread's window, which is refilled by one 512 KiB pread at the offset asked for, and the read
// step (ZipInflater::read_step) takes a chunk's bytes from the window in place: a band's chunks
// lie one after another in the file, so a thread decoding a run of them reads each megabyte of
// the file once, half a megabyte a syscall, and copies none of it again. The window belongs to the
// thread, shared by every reader on it (eight inputs decoding on two threads hold two windows,
// not sixteen); a reader's chunk is decoded start to end on one thread, so nothing refills the
// window while a chunk is being read from it.
//
// A refill reads a whole window unless the decoding task says how many more bytes it will
// read (wanted): a band's run of uncompressed chunks ends inside its last window, and reading
// the window to its end read 7 % of the 8 x 4K chain's bytes twice (the next band's chunks,
// read again by the thread that decodes them).
struct Window {
    std::uint64_t owner = 0;  // the reader whose bytes these are (0: none)
    std::uint64_t offset = 0, size = 0;
    std::uint64_t wanted = 0;  // bytes the task on this thread reads from the next refill on; 0: unknown
    detail::PageBytes bytes;
};
thread_local Window read_window;

class ReadWindow final : public detail::ChunkBytes {
  public:
    // 512 KiB: the 8 x 4K chain ran as fast with windows of 256 KiB to 2 MiB (interleaved
    // medians within 1 %), so the smallest that keeps the syscalls few (2,250 for 1.06 GB).
    static constexpr std::size_t window_bytes = std::size_t(512) << 10;
    static constexpr std::uint64_t small_read = 64 << 10;  // larger reads go straight to the file

    explicit ReadWindow(int fd) : fd_(fd), id_(next_id_++) {}
    ~ReadWindow() { ::close(fd_); }
    ReadWindow(const ReadWindow&) = delete;
    ReadWindow& operator=(const ReadWindow&) = delete;

    const std::uint8_t* view(std::uint64_t offset, std::uint64_t size) override {
        Window& w = read_window;
        const bool inside = w.owner == id_ && offset >= w.offset && size <= w.size && offset - w.offset <= w.size - size;
        if (inside) return w.bytes.data() + (offset - w.offset);
        if (size > window_bytes) return nullptr;
        if (w.bytes.empty()) w.bytes = detail::PageBytes(window_bytes);
        w.owner = 0;  // refilled: nothing of the old contents is valid if the read fails
        const std::uint64_t want = w.wanted ? std::clamp<std::uint64_t>(w.wanted, size, window_bytes) : window_bytes;
        const std::int64_t got = read_file(w.bytes.data(), want, offset);
        if (got < 0) return nullptr;
        w.wanted = w.wanted > std::uint64_t(got) ? w.wanted - std::uint64_t(got) : 0;
        w.owner = id_;
        w.offset = offset;
        w.size = std::uint64_t(got);
        return size <= w.size ? w.bytes.data() : nullptr;
    }

    // OpenEXRCore's read callback: as its default (the bytes read, short at the end of the
    // file, -1 on an error), through the window for small reads.
    static std::int64_t read(exr_const_context_t ctx, void* user, void* buffer, std::uint64_t size, std::uint64_t offset,
                             exr_stream_error_func_ptr_t error) {
        auto& self = *static_cast<ReadWindow*>(user);
        if (size <= small_read)
            if (const std::uint8_t* in_window = self.view(offset, size)) {
                std::memcpy(buffer, in_window, size);
                return std::int64_t(size);
            }
        const std::int64_t got = self.read_file(buffer, size, offset);
        if (got < 0 && error)
            error(ctx, EXR_ERR_READ_IO, "Unable to read %llu bytes: %s", static_cast<unsigned long long>(size),
                  std::strerror(errno));
        return got;
    }
    static std::int64_t size(exr_const_context_t, void* user) {
        struct stat st{};
        return fstat(static_cast<ReadWindow*>(user)->fd_, &st) == 0 ? std::int64_t(st.st_size) : -1;
    }

  private:
    // pread until `size` bytes or the end of the file.
    std::int64_t read_file(void* buffer, std::uint64_t size, std::uint64_t offset) const {
        std::uint64_t done = 0;
        while (done < size) {
            const ssize_t n = ::pread(fd_, static_cast<char*>(buffer) + done, std::size_t(size - done), off_t(offset + done));
            if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
            if (n < 0) return -1;
            if (n == 0) break;
            done += std::uint64_t(n);
        }
        return std::int64_t(done);
    }

    int fd_;
    std::uint64_t id_;  // never reused, unlike an address: a window never serves a later reader
    static inline std::atomic<std::uint64_t> next_id_{1};
};

// Where each file channel goes in the Image. Slots 0..3 are R,G,B,A; slot 4 is depth.
enum Slot { R = 0, G = 1, B = 2, A = 3, Z = 4, Skip = -1 };

struct Layout {
    bool grey = false;      // Y instead of R,G,B
    bool has_alpha = false;
    bool has_depth = false;
    std::vector<std::pair<std::string, Slot>> slots;  // file channel name -> slot

    Slot slot_of(const char* name) const {
        for (const auto& [n, s] : slots)
            if (n == name) return s;
        return Skip;
    }
};

// A chunk's pixel rectangle in image coordinates.
struct ChunkBox {
    int x, y, w, h;
};

float half_to_float(uint16_t bits) {
    Imath::half h;
    h.setBits(bits);
    return float(h);
}

// Per-thread decoding state: OpenEXRCore's pipeline owns scratch buffers that are reused
// from one chunk to the next.
struct Decoder {
    exr_decode_pipeline_t pipe{};  // zeroed, as EXR_DECODE_PIPELINE_INITIALIZER
    bool initialized = false;
    std::vector<uint16_t> halves;  // planar half channels of the current chunk
    struct HalfPlane {
        Slot slot;
        std::size_t offset;  // into halves
    };
    std::vector<HalfPlane> planes;
    detail::ZipInflater zip;  // ZIP/ZIPS inflate through libdeflate; ZIP/ZIPS/NONE unpack by lines (exr_zip.h)
    exr_const_context_t ctx;
    explicit Decoder(exr_const_context_t c) : ctx(c) {}
    ~Decoder() {
        if (initialized) exr_decoding_destroy(ctx, &pipe);
    }
};

// Reads a NUL-terminated name of at most 255 characters; false at end of file or past that.
bool read_name(std::FILE* f, std::string& name) {
    name.clear();
    for (int c; (c = std::fgetc(f)) != EOF;) {
        if (c == 0) return true;
        if (name.size() >= 255) return false;
        name += char(c);
    }
    return false;
}

// The size OpenEXR's C++ reader takes for an attribute of a fixed-size type, whatever size
// the file declares (it reads the value by its type: a box2i is 16 bytes); 0 for types read
// by their declared size or by their contents.
std::int32_t fixed_size(const std::string& type) {
    static const std::pair<const char*, std::int32_t> sizes[] = {
        {"int", 4},         {"float", 4},          {"double", 8},     {"box2i", 16},     {"box2f", 16},
        {"v2i", 8},         {"v2f", 8},            {"v2d", 16},       {"v3i", 12},       {"v3f", 12},
        {"v3d", 24},        {"m33f", 36},          {"m33d", 72},      {"m44f", 64},      {"m44d", 128},
        {"compression", 1}, {"lineOrder", 1},      {"envmap", 1},     {"deepImageState", 1},
        {"tiledesc", 9},    {"chromaticities", 32}, {"keycode", 28},  {"timecode", 8},   {"rational", 8}};
    for (const auto& [name, size] : sizes)
        if (type == name) return size;
    return 0;
}

// The bytes a channel list takes as OpenEXR's C++ reader parses it: names and 16-byte
// entries up to an empty name, read without regard to the declared size. -1 if the file
// ends first or a name runs past 255 characters.
std::int64_t channel_list_bytes(std::FILE* f) {
    const long start = std::ftell(f);
    std::string name;
    for (;;) {
        if (!read_name(f, name)) return -1;
        if (name.empty()) break;
        if (std::fseek(f, 16, SEEK_CUR) != 0) return -1;
    }
    const long end = std::ftell(f);
    std::fseek(f, start, SEEK_SET);
    return end - start;
}

// Walks the header's attributes (every header of a multi-part file) before OpenEXR reads
// them, refusing one whose size claims more bytes than the file has: OpenEXR would allocate
// what the attribute claims (a 383-byte file can claim a 1.66 GB string). OpenEXR's C++
// reader takes a fixed-size value (an int, a box2i) and a channel list by their contents,
// not by the size declared before them, so an attribute whose declared size differs is
// refused too: otherwise this walk and OpenEXR's part ways, and OpenEXR reads the next
// attribute's bytes from somewhere this walk never checked (a fuzzed deep file whose channel
// list ran 3 bytes past its size made OpenEXR read a 1.86 GB string length). Each attribute
// takes at least 6 bytes, so the walk is bounded by the file's size. A name that appears
// twice in one header is refused as well: OpenEXRCore keeps the first value and the C++
// reader the last, so the two decoders would size the same pixels differently (a fuzzed DWA
// file whose second dataWindow was wider had OpenEXR write rows past comp's band buffer).
void check_attribute_sizes(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return;  // OpenEXR reports it
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> closer(f, &std::fclose);
    struct stat st{};
    unsigned char head[8];
    if (fstat(fileno(f), &st) != 0 || std::fread(head, 1, 8, f) != 8) return;
    const std::uint64_t file_size = std::uint64_t(st.st_size);
    const bool multipart = head[5] & 0x10;  // version flags, bit 12
    std::string name, type;
    std::set<std::string> seen;  // the names in this header so far
    int header = 0;
    for (bool first_of_header = true;;) {
        if (!read_name(f, name)) return;  // truncated or malformed: OpenEXR says what is wrong
        if (name.empty()) {
            if (!multipart || first_of_header) return;  // the end of the (last) header
            first_of_header = true;
            seen.clear();
            ++header;
            continue;
        }
        first_of_header = false;
        if (!seen.insert(name).second)
            throw IoError(path, "EXR header attribute '" + name + "' appears twice in the header of part " +
                                    std::to_string(header) + "; OpenEXR's two readers take different ones");
        unsigned char size_bytes[4];
        if (!read_name(f, type) || std::fread(size_bytes, 1, 4, f) != 4) return;
        const std::int32_t size = std::int32_t(std::uint32_t(size_bytes[0]) | std::uint32_t(size_bytes[1]) << 8 |
                                               std::uint32_t(size_bytes[2]) << 16 | std::uint32_t(size_bytes[3]) << 24);
        const std::uint64_t left = file_size - std::uint64_t(std::ftell(f));
        const std::string what = "EXR header attribute '" + name + "' (" + type + ")";
        if (size < 0 || std::uint64_t(size) > left)
            throw IoError(path, what + " claims " + std::to_string(size) + " bytes, more than the " +
                                    std::to_string(left) + " bytes left in the file");
        const std::int64_t takes = type == "chlist" ? channel_list_bytes(f) : fixed_size(type);
        if (takes != 0 && takes != size)
            throw IoError(path, what + " declares " + std::to_string(size) + " bytes but its value takes " +
                                    (takes < 0 ? std::string("more than the file holds") : std::to_string(takes)));
        if (std::fseek(f, size, SEEK_CUR) != 0) return;
    }
}

std::uint64_t file_size_of(const std::string& path) {
    struct stat st{};
    return ::stat(path.c_str(), &st) == 0 ? std::uint64_t(st.st_size) : 0;
}

// An EXR window (inclusive corners) as comp's half-open Box, refused when a side is empty or
// does not fit an int (max + 1 would overflow).
Box window_box(const std::string& path, const char* which, const exr_attr_box2i_t& w) {
    const std::int64_t width = std::int64_t(w.max.x) - w.min.x + 1, height = std::int64_t(w.max.y) - w.min.y + 1;
    if (width < 1 || height < 1 || width > INT32_MAX || height > INT32_MAX || w.max.x == INT32_MAX ||
        w.max.y == INT32_MAX)
        throw IoError(path, std::string("the EXR's ") + which + " window (" + std::to_string(w.min.x) + ", " +
                                std::to_string(w.min.y) + ") - (" + std::to_string(w.max.x) + ", " +
                                std::to_string(w.max.y) + ") is not one comp can hold");
    return Box{w.min.x, w.min.y, w.max.x + 1, w.max.y + 1};
}

// Before a chunk list is built: every chunk has an 8-byte entry in the file's offset table,
// so a header claiming more chunks than the file can list is refused (a 363-byte file with a
// 2^30-row data window would otherwise build a 2^30-entry list); and one chunk's decoded
// pixels (16 bytes each, as comp holds them) are held to the memory budget.
void check_chunks(const std::string& path, const Box& data, std::int64_t chunks, std::int64_t chunk_pixels) {
    const std::uint64_t size = file_size_of(path);
    const std::int64_t table = checked_mul<std::int64_t>(chunks, 8, "the EXR's chunk offset table");
    if (std::uint64_t(table) > size)
        throw IoError(path, "the EXR header's data window " + to_string(data) + " has " + std::to_string(chunks) +
                                " chunks, more than a file of " + std::to_string(size) + " bytes can hold");
    const std::int64_t bytes = checked_mul<std::int64_t>(chunk_pixels, 16, "an EXR chunk's pixels");
    try {
        reserve_memory(std::size_t(bytes), "an EXR chunk of " + std::to_string(chunk_pixels) + " pixels");
    } catch (const LimitError& e) {
        throw IoError(path, e.what());
    }
}

}  // namespace

// RLE runs are at most 127 bytes for 2, deflate (ZIP, ZIPS, PXR24 after its 32-to-24-bit
// step) at most 1032 to 1, B44's smallest block is 3 bytes for 32; PIZ and DWA have no
// simple bound and get a generous one. Rounded up, so no file OpenEXR can write is refused.
std::uint64_t max_compression_ratio(int compression) {
    switch (compression) {
        case EXR_COMPRESSION_NONE: return 1;
        case EXR_COMPRESSION_RLE: return 64;
        case EXR_COMPRESSION_ZIPS:
        case EXR_COMPRESSION_ZIP: return 1100;
        case EXR_COMPRESSION_PXR24: return 1500;
        case EXR_COMPRESSION_B44:
        case EXR_COMPRESSION_B44A: return 12;
        default: return 65536;
    }
}

namespace {

// A tiny file cannot hold a huge image: the pixels its header declares (every full-resolution
// channel, at its stored size) must fit in the file at the compression's best ratio. This
// refuses a 1 KB file claiming 300,000 x 9 pixels before a buffer of that size is touched,
// instead of allocating (within the budget) and failing at the first chunk.
void check_declared_pixels(const std::string& path, exr_const_context_t ctx, int part, const Box& data) {
    const exr_attr_chlist_t* chlist = nullptr;
    exr_compression_t compression = EXR_COMPRESSION_LAST_TYPE;
    if (exr_get_channels(ctx, part, &chlist) != EXR_ERR_SUCCESS || !chlist ||
        exr_get_compression(ctx, part, &compression) != EXR_ERR_SUCCESS)
        return;  // OpenEXR refuses such a file later, with its own message
    std::uint64_t bytes_per_pixel = 0;
    for (int i = 0; i < chlist->num_channels; ++i) {
        const exr_attr_chlist_entry_t& e = chlist->entries[i];
        if (e.x_sampling == 1 && e.y_sampling == 1) bytes_per_pixel += e.pixel_type == EXR_PIXEL_HALF ? 2 : 4;
    }
    const std::uint64_t size = file_size_of(path);
    const std::uint64_t declared = checked_mul<std::uint64_t>(std::uint64_t(data.area()), bytes_per_pixel, "an EXR's pixels");
    const std::uint64_t ratio = max_compression_ratio(compression);
    if (declared / ratio > size)
        throw IoError(path, "the EXR header's data window " + to_string(data) + " declares " + std::to_string(declared) +
                                " bytes of pixels, more than a file of " + std::to_string(size) +
                                " bytes can hold at its compression's best ratio (" + std::to_string(ratio) + " to 1)");
}

// Every part's name and channels, for choose_part.
std::vector<PartInfo> part_infos(exr_const_context_t ctx) {
    int count = 0;
    if (exr_get_count(ctx, &count) != EXR_ERR_SUCCESS) return {};
    std::vector<PartInfo> parts(std::size_t(std::max(count, 0)));
    for (int p = 0; p < count; ++p) {
        const char* name = nullptr;
        if (exr_get_name(ctx, p, &name) == EXR_ERR_SUCCESS && name) parts[p].name = name;
        const exr_attr_chlist_t* chlist = nullptr;
        if (exr_get_channels(ctx, p, &chlist) == EXR_ERR_SUCCESS && chlist)
            for (int i = 0; i < chlist->num_channels; ++i) parts[p].channels.emplace_back(chlist->entries[i].name.str);
    }
    return parts;
}

}  // namespace

Role channel_role(const std::string& name) {
    std::string n;
    for (char ch : name) n += char(std::tolower(static_cast<unsigned char>(ch)));
    if (n == "r" || n == "red") return Role::R;
    if (n == "g" || n == "green") return Role::G;
    if (n == "b" || n == "blue") return Role::B;
    if (n == "a" || n == "alpha") return Role::A;
    if (n == "y" || n == "grey" || n == "gray" || n == "luminance") return Role::Y;
    if (n == "z" || n == "depth") return Role::Z;
    return Role::None;
}

bool is_exr(const std::string& path) {
    // Opened without blocking and read only if regular: a FIFO is not an EXR, and asking
    // must not wait for a writer (callers refuse such files with require_regular_file).
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return false;
    struct stat st{};
    unsigned char magic[4] = {};
    const bool ok = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::read(fd, magic, 4) == 4;
    ::close(fd);
    return ok && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

// Everything known about an open file: decided once at open, shared by all decodes.
struct Reader::State {
    std::string path;
    std::unique_ptr<ReadWindow> file;  // before c: the context reads through it until finished
    Context c;
    int part = 0;  // the part read (ReadOptions::part, exr_layers.h)
    bool float_colour = false;  // some colour channel (R, G, B, A or Y) is float, not half
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_compression_t compression = EXR_COMPRESSION_NONE;
    Layout layout;
    Box data, display;
    int lines = 1;                // scanlines per chunk
    std::size_t pixel_bytes = 0;  // one pixel of every channel as stored, uncompressed
    std::uint64_t chunk_leader_bytes = 8;  // a scanline chunk's y and size; a part number first in multi-part files
    int32_t tile_w = 1, tile_h = 1;
    std::vector<ChunkBox> chunks;  // in increasing y (then x)
    std::atomic<std::int64_t> nonfinite{0};
    // Declared after c, so destroyed before the context is finished.
    tbb::enumerable_thread_specific<std::unique_ptr<Decoder>> decoders;
    // Chunks that straddle a band edge, decoded whole and kept until their last row is used.
    std::map<std::size_t, Image> partial;
    // Set when OpenEXRCore cannot decode the part's compression (DWA in 3.1): OpenEXR's
    // C++ reader decodes the same rows into the same slots.
    std::unique_ptr<ImfRows> imf;

    bool list_chunks();
    // A chunk's pixels as stored uncompressed, at most 2^63 (a chunk of a hostile header).
    std::uint64_t stored_bytes(const ChunkBox& cb) const {
        const std::uint64_t pixels = std::uint64_t(std::max(cb.w, 0)) * std::uint64_t(std::max(cb.h, 0));
        constexpr std::uint64_t most = std::uint64_t(1) << 63;
        return pixel_bytes && pixels > most / pixel_bytes ? most : pixels * pixel_bytes;
    }
    // Decodes chunks[ids[k]] into *targets[k] (whose data window holds the chunk's box),
    // in parallel, each thread with its own decoder.
    void decode(const std::vector<std::size_t>& ids, const std::vector<Image*>& targets);

    // The steps of decoding one chunk, in order (decode() runs them); the two that call
    // OpenEXRCore return its result code.
    exr_result_t start_chunk(Decoder& d, const ChunkBox& cb) const;
    exr_result_t bind_channels(Decoder& d, const ChunkBox& cb, Image& img) const;
    static void widen_halves(const Decoder& d, const ChunkBox& cb, Image& img);
    std::int64_t complete_pixels(const ChunkBox& cb, Image& img) const;
};

// Reads the chunk's header and points the thread's pipeline at it (created on first use).
exr_result_t Reader::State::start_chunk(Decoder& d, const ChunkBox& cb) const {
    exr_chunk_info_t cinfo;
    exr_result_t rv = storage == EXR_STORAGE_SCANLINE
                          ? exr_read_scanline_chunk_info(c.ctx, part, cb.y, &cinfo)
                          : exr_read_tile_chunk_info(c.ctx, part, (cb.x - data.x0) / tile_w, (cb.y - data.y0) / tile_h,
                                                     0, 0, &cinfo);
    if (rv != EXR_ERR_SUCCESS) return rv;
    if (!d.initialized) {
        rv = exr_decoding_initialize(c.ctx, part, &cinfo, &d.pipe);
        d.initialized = rv == EXR_ERR_SUCCESS;
        return rv;
    }
    return exr_decoding_update(c.ctx, part, &cinfo, &d.pipe);
}

// Says where each channel of the chunk decodes to, then lets OpenEXRCore pick its routines.
exr_result_t Reader::State::bind_channels(Decoder& d, const ChunkBox& cb, Image& img) const {
    const Box& box = img.data();
    const bool want_depth = layout.has_depth && img.has_depth();
    const std::size_t row_bytes = std::size_t(box.width()) * 4 * sizeof(float);
    const std::size_t depth_row_bytes = std::size_t(box.width()) * sizeof(float);
    // Float channels decode straight into the image. Half channels decode, as half, to a
    // planar per-thread buffer and are widened after (widen_halves): OpenEXRCore 3.1's
    // specialised half->float interleaving routines store the channels in reversed order,
    // so comp does not let it pick them.
    const std::size_t plane = std::size_t(cb.w) * cb.h;
    d.planes.clear();
    // OpenEXRCore (not built with the sanitizers) writes each channel's lines as its own
    // reading of the chunk sizes them; the pointers below hold cb's pixels. Whatever a
    // hostile chunk declares, a chunk that would not fit exactly is corrupt, not decoded.
    if (d.pipe.chunk.width != cb.w || d.pipe.chunk.height != cb.h) return EXR_ERR_CORRUPT_CHUNK;
    for (int ch = 0; ch < d.pipe.channel_count; ++ch) {
        const exr_coding_channel_info_t& info = d.pipe.channels[ch];
        if (layout.slot_of(info.channel_name) != Skip && (info.width != cb.w || info.height != cb.h))
            return EXR_ERR_CORRUPT_CHUNK;
    }
    for (int ch = 0; ch < d.pipe.channel_count; ++ch) {
        exr_coding_channel_info_t& info = d.pipe.channels[ch];
        Slot s = layout.slot_of(info.channel_name);
        if (s == Skip || (s == Z && !want_depth)) {
            info.decode_to_ptr = nullptr;
            continue;
        }
        if (info.data_type == EXR_PIXEL_HALF) {
            std::size_t offset = d.planes.size() * plane;
            d.planes.push_back({s, offset});
            if (d.halves.size() < offset + plane) d.halves.resize(offset + plane);
            info.user_bytes_per_element = 2;
            info.user_data_type = EXR_PIXEL_HALF;
            info.user_pixel_stride = 2;
            info.user_line_stride = int32_t(2 * cb.w);
            info.decode_to_ptr = nullptr;  // set below, once halves stops growing
            continue;
        }
        info.user_bytes_per_element = 4;
        info.user_data_type = EXR_PIXEL_FLOAT;
        if (s == Z) {
            info.decode_to_ptr = reinterpret_cast<uint8_t*>(img.depth_row(cb.y) + (cb.x - box.x0));
            info.user_pixel_stride = sizeof(float);
            info.user_line_stride = int32_t(depth_row_bytes);
        } else {
            info.decode_to_ptr = reinterpret_cast<uint8_t*>(img.pixel(cb.x, cb.y) + s);
            info.user_pixel_stride = 4 * sizeof(float);
            info.user_line_stride = int32_t(row_bytes);
        }
    }
    for (int ch = 0, p = 0; ch < d.pipe.channel_count; ++ch) {
        exr_coding_channel_info_t& info = d.pipe.channels[ch];
        Slot s = layout.slot_of(info.channel_name);
        if (info.data_type == EXR_PIXEL_HALF && s != Skip && !(s == Z && !want_depth))
            info.decode_to_ptr = reinterpret_cast<uint8_t*>(d.halves.data() + d.planes[p++].offset);
    }
    // The unpack routine is chosen from the pointer pattern, so choose per chunk.
    const exr_result_t rv = exr_decoding_choose_default_routines(c.ctx, part, &d.pipe);
    if (rv == EXR_ERR_SUCCESS) d.zip.install(d.pipe, compression);
    return rv;
}

// Widens the chunk's half planes into the image (exactly: every half is a float).
void Reader::State::widen_halves(const Decoder& d, const ChunkBox& cb, Image& img) {
    const Box& box = img.data();
    for (const Decoder::HalfPlane& hp : d.planes) {
        const uint16_t* src = d.halves.data() + hp.offset;
        for (int y = cb.y; y < cb.y + cb.h; ++y, src += cb.w) {
            if (hp.slot == Z) {
                float* out = img.depth_row(y) + (cb.x - box.x0);
                for (int x = 0; x < cb.w; ++x) out[x] = half_to_float(src[x]);
            } else {
                float* out = img.pixel(cb.x, y) + hp.slot;
                for (int x = 0; x < cb.w; ++x) out[std::size_t(x) * 4] = half_to_float(src[x]);
            }
        }
    }
}

// Finishes the chunk while it is in cache: fills what the file lacks (G, B from grey; alpha
// 1), and returns how many of its R,G,B,A values are not finite.
std::int64_t Reader::State::complete_pixels(const ChunkBox& cb, Image& img) const {
    std::int64_t bad = 0;
    for (int y = cb.y; y < cb.y + cb.h; ++y) {
        float* p = img.pixel(cb.x, y);
        for (int x = 0; x < cb.w; ++x, p += 4) {
            if (layout.grey) p[1] = p[2] = p[0];
            if (!layout.has_alpha) p[3] = 1.f;
            bad += !std::isfinite(p[0]) + !std::isfinite(p[1]) + !std::isfinite(p[2]) + !std::isfinite(p[3]);
        }
    }
    return bad;
}

void Reader::State::decode(const std::vector<std::size_t>& ids, const std::vector<Image*>& targets) {
    std::mutex error_mutex;
    std::string error;
    auto decode_range = [&](const tbb::blocked_range<std::size_t>& range) {
        // One decoder per thread for the reader's life: its buffers are allocated (and
        // first-touched) once, not once per range or band.
        std::unique_ptr<Decoder>& mine = decoders.local();
        if (!mine) {
            mine = std::make_unique<Decoder>(c.ctx);
            mine->zip.read_from(file.get());
        }
        Decoder& d = *mine;
        // An uncompressed part's chunks have a known size: the run's bytes, leaders included.
        struct ForgetWanted {
            ~ForgetWanted() { read_window.wanted = 0; }  // on every way out of the task
        } forget;
        if (compression == EXR_COMPRESSION_NONE && storage == EXR_STORAGE_SCANLINE) {
            // Saturated at a window a chunk and a window of chunks: a hint, never an overflow.
            constexpr std::uint64_t cap = ReadWindow::window_bytes;
            const std::uint64_t chunk = std::min(cap, chunk_leader_bytes + stored_bytes(chunks[ids[range.begin()]]));
            read_window.wanted = std::min<std::uint64_t>(range.size(), cap) * chunk;
        }
        std::int64_t local_bad = 0;
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
            const ChunkBox& cb = chunks[ids[k]];
            Image& img = *targets[k];
            exr_result_t rv = start_chunk(d, cb);
            if (rv == EXR_ERR_SUCCESS) rv = bind_channels(d, cb, img);
            if (rv == EXR_ERR_SUCCESS) rv = exr_decoding_run(c.ctx, part, &d.pipe);
            if (rv != EXR_ERR_SUCCESS) {
                std::lock_guard lock(error_mutex);
                if (error.empty())
                    error = "chunk at y=" + std::to_string(cb.y) + " x=" + std::to_string(cb.x) + ": " + core_error(rv);
                return;
            }
            widen_halves(d, cb, img);
            // RGBA that went through the four-float path is complete and already counted.
            const std::int64_t counted = d.zip.nonfinite();
            local_bad += counted >= 0 && !layout.grey && layout.has_alpha ? counted : complete_pixels(cb, img);
        }
        nonfinite += local_bad;
    };
    // A task decodes at least a read window's worth of chunks (they lie one after another in
    // the file): a thread taking a single chunk of another's run would refill its own window
    // with bytes the first thread has already read.
    std::size_t grain = 1;
    if (!ids.empty()) {
        const std::uint64_t chunk = std::max<std::uint64_t>(1, stored_bytes(chunks[ids.front()]));
        grain = std::size_t(std::max<std::uint64_t>(1, ReadWindow::window_bytes / chunk));
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ids.size(), grain), decode_range);
    if (!error.empty()) throw IoError(path, "cannot decode EXR " + error);
}

// The chunk list: for scanlines every chunk; for tiles the tiles of level 0. Checked
// against the file's size first (check_chunks). False when OpenEXR gives no chunk layout
// the fast path decodes.
bool Reader::State::list_chunks() {
    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t n = 0;
        if (exr_get_scanlines_per_chunk(c.ctx, part, &n) != EXR_ERR_SUCCESS || n < 1) return false;
        lines = n;
        check_chunks(path, data, (std::int64_t(data.height()) + n - 1) / n, std::int64_t(data.width()) * n);
        check_declared_pixels(path, c.ctx, part, data);
        for (int y = data.y0; y < data.y1; y += n) chunks.push_back({data.x0, y, data.width(), std::min(n, data.y1 - y)});
        return true;
    }
    int32_t tw = 0, th = 0, lw = 0, lh = 0;
    if (exr_get_tile_sizes(c.ctx, part, 0, 0, &tw, &th) != EXR_ERR_SUCCESS ||
        exr_get_level_sizes(c.ctx, part, 0, 0, &lw, &lh) != EXR_ERR_SUCCESS || tw < 1 || th < 1)
        return false;
    if (lw != data.width() || lh != data.height()) return false;
    tile_w = tw;
    tile_h = th;
    const std::int64_t across = (std::int64_t(lw) + tw - 1) / tw, down = (std::int64_t(lh) + th - 1) / th;
    check_chunks(path, data, across * down, std::int64_t(tw) * th);
    check_declared_pixels(path, c.ctx, part, data);
    for (int ty = 0; ty < down; ++ty)
        for (int tx = 0; tx < across; ++tx)
            chunks.push_back({data.x0 + tx * tw, data.y0 + ty * th, std::min(tw, lw - tx * tw), std::min(th, lh - ty * th)});
    return true;
}

Reader::Reader(std::unique_ptr<State> s) : s_(std::move(s)) {}
Reader::~Reader() = default;
const Box& Reader::data() const { return s_->data; }
const Box& Reader::display() const { return s_->display; }
bool Reader::has_depth() const { return s_->layout.has_depth; }
std::int64_t Reader::nonfinite() const { return s_->nonfinite; }

std::unique_ptr<Reader> Reader::open(const std::string& path, const ReadOptions& options, ReadReport* report) {
    auto s = std::make_unique<State>();
    s->path = path;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &remember_core_error;
    last_core_message.clear();
    check_attribute_sizes(path);
    // Unopenable files are left to OpenEXRCore, which says why.
    if (const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC); fd >= 0) {
        s->file = std::make_unique<ReadWindow>(fd);
        init.user_data = s->file.get();
        init.read_fn = &ReadWindow::read;
        init.size_fn = &ReadWindow::size;
    }
    if (exr_start_read(&s->c.ctx, path.c_str(), &init) != EXR_ERR_SUCCESS) return nullptr;
    exr_context_t ctx = s->c.ctx;
    std::string part_note;
    s->part = choose_part(path, part_infos(ctx), options.part, part_note);

    if (exr_get_storage(ctx, s->part, &s->storage) != EXR_ERR_SUCCESS) return nullptr;
    if (s->storage != EXR_STORAGE_SCANLINE && s->storage != EXR_STORAGE_TILED) return nullptr;

    const exr_attr_chlist_t* chlist = nullptr;
    if (exr_get_channels(ctx, s->part, &chlist) != EXR_ERR_SUCCESS || !chlist) return nullptr;
    std::vector<std::string> names;
    for (int i = 0; i < chlist->num_channels; ++i) {
        // Luminance/chroma files (Y with subsampled RY, BY) are not grey: leave them to
        // the general path rather than drop their chroma.
        if (!std::strcmp(chlist->entries[i].name.str, "RY") || !std::strcmp(chlist->entries[i].name.str, "BY"))
            return nullptr;
        names.emplace_back(chlist->entries[i].name.str);
    }
    require_layer(path, names, options.layer);
    // The first channel of each role in the chosen layer, as the general path picks them.
    const RoleIndex first = find_roles(names, options.layer);
    Layout& layout = s->layout;
    const bool rgb = first[Role::R] >= 0 && first[Role::G] >= 0 && first[Role::B] >= 0;
    if (!rgb && first[Role::Y] < 0) return nullptr;
    layout.grey = !rgb;
    layout.has_alpha = first[Role::A] >= 0;
    layout.has_depth = first[Role::Z] >= 0;
    auto use = [&](Role role, Slot slot) -> bool {
        int i = first[role];
        if (i < 0) return true;
        const exr_attr_chlist_entry_t& e = chlist->entries[i];
        if (e.pixel_type != EXR_PIXEL_HALF && e.pixel_type != EXR_PIXEL_FLOAT) return false;
        if (e.x_sampling != 1 || e.y_sampling != 1) return false;
        layout.slots.emplace_back(e.name.str, slot);
        if (slot != Z) s->float_colour = s->float_colour || e.pixel_type == EXR_PIXEL_FLOAT;
        return true;
    };
    bool ok = rgb ? use(Role::R, R) && use(Role::G, G) && use(Role::B, B) : use(Role::Y, R);
    ok = ok && use(Role::A, A) && use(Role::Z, Z);
    if (!ok) return nullptr;  // uint or subsampled channels: the general path converts them

    exr_attr_box2i_t dw, disp;
    if (exr_get_data_window(ctx, s->part, &dw) != EXR_ERR_SUCCESS || exr_get_display_window(ctx, s->part, &disp) != EXR_ERR_SUCCESS)
        return nullptr;
    // EXR windows are inclusive; comp's boxes are half-open.
    s->data = window_box(path, "data", dw);
    s->display = window_box(path, "display", disp);
    if (!s->list_chunks()) return nullptr;
    exr_compression_t& compression = s->compression;
    if (exr_get_compression(ctx, s->part, &compression) != EXR_ERR_SUCCESS) return nullptr;
    bool wide = false;
    if (int parts = 1; exr_get_count(ctx, &parts) == EXR_ERR_SUCCESS && parts > 1) s->chunk_leader_bytes = 12;
    for (int i = 0; i < chlist->num_channels; ++i) {
        wide = wide || chlist->entries[i].pixel_type != EXR_PIXEL_HALF;
        s->pixel_bytes += chlist->entries[i].pixel_type == EXR_PIXEL_HALF ? 2 : 4;
    }
    if (!core_decodes(compression, wide)) {
        std::vector<std::pair<std::string, int>> slots(layout.slots.begin(), layout.slots.end());
        s->imf = std::make_unique<ImfRows>(path, s->part, s->data, std::move(slots));
    }
    if (report) {
        report->channels = names;
        report->had_alpha = layout.has_alpha;
        report->colour_channels = layout.grey ? 1 : 3;
        report->data_type = s->float_colour ? "float" : "half";
        report->part = part_note;
        report->part_index = s->part;
        report->metadata = detail::read_exr_metadata(path, s->part);
        report->other_channels = find_other_channels(path, s->part, options.layer);
    }
    return std::unique_ptr<Reader>(new Reader(std::move(s)));
}

void Reader::read_rows(Image& band) {
    State& s = *s_;
    const Box& b = band.data();
    if (b.empty()) return;
    if (b.x0 != s.data.x0 || b.x1 != s.data.x1 || !s.data.contains(b))
        throw Error("EXR reader: band " + to_string(b) + " is not a run of whole rows of " + to_string(s.data));
    if (s.imf) {
        s.imf->read_rows(band);
        s.nonfinite += s.complete_pixels(ChunkBox{b.x0, b.y0, b.width(), b.height()}, band);
        return;
    }
    std::vector<std::size_t> ids;
    std::vector<Image*> targets;
    std::vector<std::size_t> straddling;
    for (std::size_t i = 0; i < s.chunks.size(); ++i) {
        const ChunkBox& cb = s.chunks[i];
        if (cb.y + cb.h <= b.y0 || cb.y >= b.y1) continue;
        if (cb.y >= b.y0 && cb.y + cb.h <= b.y1) {
            ids.push_back(i);
            targets.push_back(&band);
            continue;
        }
        // The chunk crosses the band's edge: decode it whole once, copy rows from it.
        straddling.push_back(i);
        if (!s.partial.count(i)) {
            Box box{cb.x, cb.y, cb.x + cb.w, cb.y + cb.h};
            auto [it, _] = s.partial.emplace(i, Image(box, box, Init::Uninitialized, s.layout.has_depth && band.has_depth()));
            ids.push_back(i);
            targets.push_back(&it->second);
        }
    }
    s.decode(ids, targets);
    for (std::size_t i : straddling) {
        const Image& part = s.partial.at(i);
        const Box rows = intersect(part.data(), b);
        for (int y = rows.y0; y < rows.y1; ++y) {
            std::memcpy(band.pixel(rows.x0, y), part.pixel(rows.x0, y), std::size_t(rows.width()) * 4 * sizeof(float));
            if (band.has_depth() && part.has_depth())
                std::memcpy(band.depth_row(y) + (rows.x0 - b.x0), part.depth_row(y) + (rows.x0 - part.data().x0),
                            std::size_t(rows.width()) * sizeof(float));
        }
        if (part.data().y1 <= b.y1) s.partial.erase(i);  // its last rows are used
    }
}

std::optional<Image> read(const std::string& path, const ReadOptions& options, ReadReport& report) {
    std::unique_ptr<Reader> reader = Reader::open(path, options, &report);
    if (!reader) return std::nullopt;
    // Every pixel of the data window is decoded into, so no zero-fill first.
    Image img(reader->display(), reader->data(), Init::Uninitialized, reader->has_depth());
    reader->read_rows(img);
    report.nonfinite = reader->nonfinite();
    return img;
}

namespace {

struct CompressionName {
    const char* name;
    Imf::Compression value;
};
constexpr CompressionName compression_names[] = {
    {"none", Imf::NO_COMPRESSION},   {"rle", Imf::RLE_COMPRESSION},   {"zips", Imf::ZIPS_COMPRESSION},
    {"zip", Imf::ZIP_COMPRESSION},   {"piz", Imf::PIZ_COMPRESSION},   {"pxr24", Imf::PXR24_COMPRESSION},
    {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION}, {"dwaa", Imf::DWAA_COMPRESSION},
    {"dwab", Imf::DWAB_COMPRESSION},
};

struct ParsedCompression {
    Imf::Compression value = Imf::ZIP_COMPRESSION;
    std::optional<double> level;
};

// zlib's levels are the integers 0 to 9; a DWA level is any finite non-negative float.
// Checked here, so no level reaches a conversion it does not fit (int(1e308) is undefined).
double parse_level(const std::string& text, const std::string& level, Imf::Compression value) {
    if (value == Imf::ZIP_COMPRESSION || value == Imf::ZIPS_COMPRESSION) {
        const bool digit = level.size() == 1 && level[0] >= '0' && level[0] <= '9';
        if (!digit) throw Error("EXR compression '" + text + "': level '" + level + "' is not an integer from 0 to 9");
        return double(level[0] - '0');
    }
    char* end = nullptr;
    double v = std::strtod(level.c_str(), &end);
    if (*end != '\0' || !(v >= 0) || !(v <= std::numeric_limits<float>::max()))
        throw Error("EXR compression '" + text + "': level '" + level + "' is not a finite non-negative number");
    return v;
}

ParsedCompression parse_compression(const std::string& text) {
    ParsedCompression out;
    if (text.empty()) return out;
    std::string name = text, level;
    if (auto colon = text.find(':'); colon != std::string::npos) {
        name = text.substr(0, colon);
        level = text.substr(colon + 1);
    }
    bool found = false;
    for (const auto& c : compression_names)
        if (name == c.name) {
            out.value = c.value;
            found = true;
        }
    if (!found) {
        std::string known;
        for (const auto& c : compression_names) known += (known.empty() ? "" : ", ") + std::string(c.name);
        throw Error("unknown EXR compression '" + text + "' (known: " + known + ")");
    }
    if (!level.empty()) out.level = parse_level(text, level, out.value);
    return out;
}

// float -> half, round to nearest even. F16C's conversion rounds the same way as Imath's
// (both IEEE round-to-nearest-even, overflow to infinity) and is ~10x faster.
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx,f16c"))) void to_half_f16c(const float* in, uint16_t* out, std::size_t n) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8)
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                         _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
    for (; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}
#endif

void to_half(const float* in, uint16_t* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
#if defined(__clang__)
    // clang 14 knows no "f16c" feature name here; every AVX2 CPU has F16C.
    static const bool f16c = __builtin_cpu_supports("avx2");
#else
    static const bool f16c = __builtin_cpu_supports("f16c") && __builtin_cpu_supports("avx");
#endif
    if (f16c) return to_half_f16c(in, out, n);
#endif
    for (std::size_t i = 0; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}

int exr_threads() {
    // OpenEXR compresses lines on its global thread pool; size it once to the machine.
    static int n = [] {
        int t = std::max(1, tbb::info::default_concurrency());
        if (Imf::globalThreadCount() < t) Imf::setGlobalThreadCount(t);
        return t;
    }();
    return n;
}

}  // namespace

void check_compression(const std::string& compression) { parse_compression(compression); }

AtomicStream::AtomicStream(detail::AtomicFile& file) : Imf::OStream(file.target().c_str()), file_(file) {}
void AtomicStream::write(const char c[], int n) {
    if (!file_.write(c, std::size_t(n))) Iex::throwErrnoExc("%T.", file_.error());
}
uint64_t AtomicStream::tellp() { return file_.tell(); }
void AtomicStream::seekp(uint64_t pos) {
    if (!file_.seek(pos)) Iex::throwErrnoExc("%T.", file_.error());
}

void check_header_sizes(const std::string& path) { check_attribute_sizes(path); }

struct Writer::State {
    std::string path;  // the target, for messages
    Box data;
    PixelType type;
    bool depth;
    int next_y;
    Imf::Compression compression;
    std::unique_ptr<AtomicStream> stream;  // declared before out, which writes into it as it closes
    std::unique_ptr<Imf::OutputFile> out;  // every compression but ZIP and ZIPS
    std::unique_ptr<ZipChunkWriter> zip;    // ZIP and ZIPS (exr_write_zip.h)
    std::unique_ptr<uint16_t[]> halves;  // one strip of half RGBA, reused
    int strip_rows = 0;
    std::unique_ptr<OtherChannelRows> other;  // an input's other channels, read strip by strip

    // The next `rows` rows, from y0, through whichever writer the compression has.
    void write_pixels(const Imf::FrameBuffer& fb, int y0, int rows) {
        if (zip) return zip->write_pixels(fb, y0, rows);
        out->setFrameBuffer(fb);
        out->writePixels(rows);
    }
};

Writer::Writer(detail::AtomicFile& file, const Box& display_in, const Box& data, PixelType type,
               const std::string& compression, const WriterExtras& extras)
    : s_(std::make_unique<State>()) {
    const bool depth = extras.depth;
    State& s = *s_;
    const std::string& path = file.target();
    s.path = path;
    s.data = data;
    s.type = type;
    s.depth = depth;
    s.next_y = data.y0;
    if (data.empty()) throw IoError(path, "EXR cannot store an empty data window");
    ParsedCompression comp;
    try {
        comp = parse_compression(compression);
    } catch (const Error& e) {
        throw IoError(path, e.what());
    }
    s.compression = comp.value;
    const Box display = display_in.empty() ? data : display_in;
    Imath::Box2i imf_display({display.x0, display.y0}, {display.x1 - 1, display.y1 - 1});
    Imath::Box2i imf_data({data.x0, data.y0}, {data.x1 - 1, data.y1 - 1});
    Imf::Header header(imf_display, imf_data, 1.f, Imath::V2f(0, 0), 1.f, Imf::INCREASING_Y, comp.value);
    if (comp.level) {
        if (comp.value == Imf::ZIP_COMPRESSION || comp.value == Imf::ZIPS_COMPRESSION)
            header.zipCompressionLevel() = int(*comp.level);
        else if (comp.value == Imf::DWAA_COMPRESSION || comp.value == Imf::DWAB_COMPRESSION)
            header.dwaCompressionLevel() = float(*comp.level);
    }
    if (extras.metadata) detail::add_metadata(header, *extras.metadata);
    if (extras.other_channels && !extras.other_channels->empty()) {
        s.other = std::make_unique<OtherChannelRows>(*extras.other_channels, path);
        s.other->add_to(header);
    }
    Imf::PixelType pt = type == PixelType::Half ? Imf::HALF : Imf::FLOAT;
    for (const char* n : {"R", "G", "B", "A"}) header.channels().insert(n, Imf::Channel(pt));
    // Depth stays float even in a half file: half has 11 bits, too few for Z tests.
    if (depth) header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    try {
        if (comp.value == Imf::ZIP_COMPRESSION || comp.value == Imf::ZIPS_COMPRESSION) {
            // A level asked for is libdeflate's; none is ISA-L's fast deflate (docs/cli.md).
            const std::optional<int> level = comp.level ? std::optional<int>(int(*comp.level)) : std::nullopt;
            s.zip = std::make_unique<ZipChunkWriter>(file, header, level);
        } else {
            s.stream = std::make_unique<AtomicStream>(file);
            // Uncompressed lines need no work a pool could share, only OpenEXR's copy into its
            // line buffer: on the pool each line costs a hand-over (a semaphore post and wait),
            // inline it costs nothing more.
            const int threads = comp.value == Imf::NO_COMPRESSION ? 0 : exr_threads();
            s.out = std::make_unique<Imf::OutputFile>(*s.stream, header, threads);
        }
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot write EXR: ") + e.what());
    }
}

Writer::~Writer() = default;

void Writer::write_rows(const Image& band) {
    State& s = *s_;
    const Box& b = band.data();
    if (b.empty()) return;
    if (b.x0 != s.data.x0 || b.x1 != s.data.x1 || b.y0 != s.next_y || b.y1 > s.data.y1)
        throw IoError(s.path, "EXR writer: band " + to_string(b) + " is not the next run of whole rows of " +
                                  to_string(s.data) + " (next row " + std::to_string(s.next_y) + ")");
    if (!s.out && !s.zip) throw IoError(s.path, "EXR writer: already finished");
    const int w = b.width();
    // OpenEXR addresses a slice as base + x * xStride + y * yStride for absolute (x, y), so
    // the base is the buffer moved back by the origin of the rows it holds (pointer
    // arithmetic on integers: the moved pointer may lie outside the buffer).
    auto base = [&](const void* first, int y0, std::size_t xstride, std::size_t ystride) {
        std::intptr_t p = reinterpret_cast<std::intptr_t>(first) - std::intptr_t(b.x0) * std::intptr_t(xstride) -
                          std::intptr_t(y0) * std::intptr_t(ystride);
        return reinterpret_cast<char*>(p);
    };
    const char* names[4] = {"R", "G", "B", "A"};
    try {
        Imf::FrameBuffer fb;
        std::vector<float> no_depth;  // +inf rows, when the band has no depth but the file does
        if (s.depth) {
            const float* z = nullptr;
            std::size_t zys = sizeof(float) * std::size_t(w);
            if (band.has_depth()) {
                z = band.depth_row(b.y0);
            } else {
                no_depth.assign(std::size_t(w), std::numeric_limits<float>::infinity());
                z = no_depth.data();
                zys = 0;  // every row reads the same +inf row
            }
            fb.insert("Z", Imf::Slice(Imf::FLOAT, base(z, b.y0, sizeof(float), zys), sizeof(float), zys));
        }
        if (s.type == PixelType::Float && !s.other) {
            const std::size_t xs = 4 * sizeof(float), ys = std::size_t(band.row_stride()) * sizeof(float);
            for (int c = 0; c < 4; ++c)
                fb.insert(names[c], Imf::Slice(Imf::FLOAT, base(band.row(b.y0) + c, b.y0, xs, ys), xs, ys));
            s.write_pixels(fb, b.y0, b.height());
            s.next_y = b.y1;
            return;
        }
        // OpenEXR converts pixel types when reading but not when writing, so half output
        // is converted here, a strip at a time into one reused buffer (a whole-image half
        // copy would cost its first-touch page faults); an input's other channels are read
        // a strip at a time too. 256 rows is a whole number of every compression's line
        // blocks, so OpenEXR still compresses blocks in parallel.
        const bool half = s.type == PixelType::Half;
        if (!s.strip_rows) s.strip_rows = std::min(256, s.data.height());
        if (half && !s.halves) s.halves.reset(new uint16_t[std::size_t(s.strip_rows) * w * 4]);
        const std::size_t hxs = 4 * sizeof(uint16_t), hys = hxs * std::size_t(w);
        const std::size_t fxs = 4 * sizeof(float), fys = std::size_t(band.row_stride()) * sizeof(float);
        for (int y0 = b.y0; y0 < b.y1; y0 += s.strip_rows) {
            const int rows = std::min(s.strip_rows, b.y1 - y0);
            uint16_t* halves = s.halves.get();
            if (half) {
                tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8), [&](const tbb::blocked_range<int>& r) {
                    for (int y = r.begin(); y != r.end(); ++y)
                        to_half(band.row(y0 + y), halves + std::size_t(y) * w * 4, std::size_t(w) * 4);
                });
            }
            for (int c = 0; c < 4; ++c)
                fb.insert(names[c], half ? Imf::Slice(Imf::HALF, base(halves + c, y0, hxs, hys), hxs, hys)
                                         : Imf::Slice(Imf::FLOAT, base(band.row(b.y0) + c, b.y0, fxs, fys), fxs, fys));
            if (s.other) s.other->insert(fb, Box{b.x0, y0, b.x1, y0 + rows});
            s.write_pixels(fb, y0, rows);
        }
        s.next_y = b.y1;
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(s.path, std::string("cannot write EXR: ") + e.what());
    }
}

void Writer::finish() {
    State& s = *s_;
    if (s.next_y != s.data.y1)
        throw IoError(s.path, "EXR writer: rows " + std::to_string(s.next_y) + " to " + std::to_string(s.data.y1) +
                                  " were never written");
    try {
        if (s.zip) s.zip->finish();
        s.zip.reset();
        s.out.reset();  // closes the file
    } catch (const std::exception& e) {
        throw IoError(s.path, std::string("cannot finish writing EXR: ") + e.what());
    }
}

void write(const Image& image, detail::AtomicFile& file, PixelType type, const std::string& compression,
           WriterExtras extras) {
    // OpenEXR cannot store an empty data window; one transparent pixel at the frame's
    // origin is the same picture, since everything outside a data window is (0,0,0,0).
    const Image* src = &image;
    Image blank;
    if (image.empty()) {
        Box display = image.display().empty() ? Box{0, 0, 1, 1} : image.display();
        blank = Image(display, Box{display.x0, display.y0, display.x0 + 1, display.y0 + 1}, Init::Zero,
                      image.has_depth());
        src = &blank;
    }
    extras.depth = src->has_depth();
    Writer writer(file, src->display(), src->data(), type, compression, extras);
    writer.write_rows(*src);
    writer.finish();
}

}  // namespace comp::exr

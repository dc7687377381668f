// comp — ZIP and ZIPS EXR chunks inflated by libdeflate and deflated by ISA-L (or libdeflate
// at a level asked for), in place of the zlib steps of OpenEXRCore (reading) and OpenEXR
// (writing, exr_write_zip.h).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <openexr.h>

struct libdeflate_decompressor;
struct libdeflate_compressor;
struct isal_zstream;

namespace comp::detail {

// Where a chunk's stored bytes can be seen in place (the fast reader's read window,
// exr_io.cpp), so that the read step hands them on instead of copying them out of the file.
class ChunkBytes {
  public:
    // The `size` bytes at `offset`, valid until this thread's next read; nullptr when they are
    // not there (past the end of the file, or larger than the window).
    virtual const std::uint8_t* view(std::uint64_t offset, std::uint64_t size) = 0;

  protected:
    ~ChunkBytes() = default;
};

// One per decoding thread (it holds libdeflate's state; the chunk-sized buffers, packed
// bytes included, are the thread's, shared by every inflater on it and kept for the thread's
// life at the size of the largest chunk it decoded; the readers hold a chunk to the budget).
// install() replaces the pipeline's read and decompress steps for ZIP and ZIPS parts after
// exr_decoding_choose_default_routines; the file's bytes mean the same either way: a zlib
// stream (checked by its Adler-32) of the chunk's bytes split into even and odd halves and
// delta-coded, which inflate() undoes as OpenEXR's own routine does. When every channel of
// the chunk is full resolution and each wanted one is decoded unconverted, install() also
// takes over the unpack step: a chunk's lines are summed and interleaved one at a time and
// copied straight to the channels' decode_to_ptr (four float channels into one interleaved
// buffer by 4x4 transposes), never through OpenEXRCore's chunk-sized unpacked buffer.
class ZipInflater {
  public:
    ZipInflater();
    ~ZipInflater();
    ZipInflater(const ZipInflater&) = delete;
    ZipInflater& operator=(const ZipInflater&) = delete;

    // Takes over pipe's decompress step (and unpack step, as above) when the part is ZIP or
    // ZIPS, and the unpack step alone of an uncompressed part (its chunks' lines are the
    // planned lines as they lie); a no-op otherwise. Call again for every chunk: the plan
    // reads pipe's channels.
    void install(exr_decode_pipeline_t& pipe, exr_compression_t compression);
    // Where install()'s read step finds a chunk's bytes in place; without one it reads them
    // into the thread's buffer.
    void read_from(ChunkBytes* bytes) { bytes_ = bytes; }

    // After the chunk is decoded: how many of its values are not finite, when it went through
    // the four-float path (which counts them as it stores them); -1 when it did not.
    std::int64_t nonfinite() const { return nonfinite_; }

    // The chunk's packed bytes to its unpacked bytes; false when the stream is corrupt or
    // does not inflate to exactly `unpacked_size` bytes.
    bool inflate(const void* packed, std::size_t packed_size, void* unpacked, std::size_t unpacked_size);

  private:
    // One wanted channel's bytes in a line of the chunk, and where they go.
    struct ChannelRun {
        std::size_t offset, bytes;  // in the line
        std::uint8_t* to;           // the channel's decode_to_ptr (line 0)
        std::int32_t pixel_stride, line_stride;
        std::int16_t element;  // bytes per value: 2 or 4
    };
    static exr_result_t read_step(exr_decode_pipeline_t* pipe);
    static exr_result_t decompress_step(exr_decode_pipeline_t* pipe);
    static exr_result_t unpack_step(exr_decode_pipeline_t* pipe);
    bool plan_direct(const exr_decode_pipeline_t& pipe);
    void plan_quad();
    const std::uint8_t* inflate_deltas(const void* packed, std::size_t packed_size, std::size_t unpacked_size);
    bool inflate_to_channels(const exr_decode_pipeline_t& pipe);
    void scatter_line(const std::uint8_t* line, int y);

    libdeflate_decompressor* decompressor_;
    bool zip_ = false;      // the part is ZIP or ZIPS (else uncompressed)
    bool direct_ = false;   // the current chunk's channels are planned (runs_)
    bool written_ = false;  // decompress_step wrote the current chunk's channels itself
    exr_result_t (*core_unpack_)(exr_decode_pipeline_t*) = nullptr;  // for the chunks it did not
    exr_result_t (*core_read_)(exr_decode_pipeline_t*) = nullptr;    // for an empty chunk
    ChunkBytes* bytes_ = nullptr;
    std::vector<ChannelRun> runs_;
    std::size_t line_bytes_ = 0;  // every channel's bytes in one line
    bool quad_ = false;           // runs_ are four floats interleaved: quad_order_[k] goes to +4k
    std::int64_t nonfinite_ = -1;           // counted by scatter_line on the four-float path
    std::size_t quad_order_[4] = {};
};

// The writing side, one per encoding thread: the inverse of ZipInflater::inflate. With no
// level, ISA-L's igzip deflates (level 2: on the 8 x 4K chain's float output about 4x
// libdeflate's level 4 in CPU time, for a file 2.5 % larger, docs/cli.md); with a level,
// libdeflate at it (0-12; 1-9 compress about as zlib's levels of the same number do), for the
// smaller files. Either writes a zlib stream that every zlib inflate reads.
class ZipDeflater {
  public:
    explicit ZipDeflater(std::optional<int> libdeflate_level);
    ~ZipDeflater();
    ZipDeflater(const ZipDeflater&) = delete;
    ZipDeflater& operator=(const ZipDeflater&) = delete;

    // A chunk's unpacked bytes as the bytes the file stores: the zlib stream in `packed`,
    // or the bytes themselves (copied into `packed`) when deflating would not make them
    // smaller, which is how an EXR marks a chunk stored raw. Returns the stored size.
    std::size_t deflate(const void* unpacked, std::size_t unpacked_size, std::vector<std::uint8_t>& packed);

  private:
    std::size_t deflate_isal(const std::uint8_t* predicted, std::size_t n, std::uint8_t* out);

    libdeflate_compressor* compressor_ = nullptr;  // with a level; otherwise ISA-L's state:
    std::unique_ptr<isal_zstream> isal_;            // 80 KB, too big for a task's stack
    std::vector<std::uint8_t> isal_level_buf_;      // its level's hash tables (~330 KB)
    std::vector<std::uint8_t> scratch_;
};

}  // namespace comp::detail

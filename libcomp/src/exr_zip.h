// comp — ZIP and ZIPS EXR chunks inflated and deflated by libdeflate, in place of the zlib
// steps of OpenEXRCore (reading) and OpenEXR (writing, exr_write_zip.h).
#pragma once

#include <cstdint>
#include <vector>

#include <openexr.h>

struct libdeflate_decompressor;
struct libdeflate_compressor;

namespace comp::detail {

// One per decoding thread (it holds libdeflate's state and a chunk-sized scratch buffer).
// install() replaces the pipeline's decompress step for ZIP and ZIPS parts after
// exr_decoding_choose_default_routines; the file's bytes mean the same either way: a zlib
// stream (checked by its Adler-32) of the chunk's bytes split into even and odd halves and
// delta-coded, which inflate() undoes as OpenEXR's own routine does.
class ZipInflater {
  public:
    ZipInflater();
    ~ZipInflater();
    ZipInflater(const ZipInflater&) = delete;
    ZipInflater& operator=(const ZipInflater&) = delete;

    // Takes over pipe's decompress step when the part is ZIP or ZIPS (a no-op otherwise).
    void install(exr_decode_pipeline_t& pipe, exr_compression_t compression);

    // The chunk's packed bytes to its unpacked bytes; false when the stream is corrupt or
    // does not inflate to exactly `unpacked_size` bytes.
    bool inflate(const void* packed, std::size_t packed_size, void* unpacked, std::size_t unpacked_size);

  private:
    static exr_result_t decompress_step(exr_decode_pipeline_t* pipe);
    libdeflate_decompressor* decompressor_;
    std::vector<std::uint8_t> scratch_;
};

// The writing side, one per encoding thread: the inverse of ZipInflater::inflate, at a
// libdeflate level (0-12; 1-9 compress about as zlib's levels of the same number do).
class ZipDeflater {
  public:
    explicit ZipDeflater(int level);
    ~ZipDeflater();
    ZipDeflater(const ZipDeflater&) = delete;
    ZipDeflater& operator=(const ZipDeflater&) = delete;

    // A chunk's unpacked bytes as the bytes the file stores: the zlib stream in `packed`,
    // or the bytes themselves (copied into `packed`) when deflating would not make them
    // smaller, which is how an EXR marks a chunk stored raw. Returns the stored size.
    std::size_t deflate(const void* unpacked, std::size_t unpacked_size, std::vector<std::uint8_t>& packed);

  private:
    libdeflate_compressor* compressor_;
    std::vector<std::uint8_t> scratch_;
};

}  // namespace comp::detail

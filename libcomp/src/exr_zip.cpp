// comp — ZIP and ZIPS EXR chunks inflated by libdeflate (exr_zip.h). libdeflate inflates a
// whole buffer 2-3x faster than zlib's streaming inflate; an EXR chunk is a whole buffer.
#include "exr_zip.h"

#include <cstring>
#include <new>

#include <libdeflate.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace comp::detail {
namespace {

// Undoes the ZIP predictor: each byte was stored as the difference (+128) from the one
// before it, so the bytes are a running sum. SSE2 sums 16 at a time (shift-and-add in four
// steps, then the previous block's last byte added to all); the scalar loop does the rest.
// The carry from block to block stays in a register (its last byte spread to all 16 lanes
// by three unpacks), so the blocks' own sums do not wait on a store and a reload.
void undo_deltas(std::uint8_t* bytes, std::size_t n) {
    std::size_t i = 1;
#if defined(__SSE2__)
    if (n > 16) {
        const __m128i bias = _mm_set1_epi8(char(-128));
        __m128i carry = _mm_set1_epi8(char(bytes[0]));
        for (; i + 16 <= n; i += 16) {
            __m128i x = _mm_add_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(bytes + i)), bias);
            x = _mm_add_epi8(x, _mm_slli_si128(x, 1));
            x = _mm_add_epi8(x, _mm_slli_si128(x, 2));
            x = _mm_add_epi8(x, _mm_slli_si128(x, 4));
            x = _mm_add_epi8(x, _mm_slli_si128(x, 8));
            x = _mm_add_epi8(x, carry);
            _mm_storeu_si128(reinterpret_cast<__m128i*>(bytes + i), x);
            const __m128i high = _mm_unpackhi_epi16(_mm_unpackhi_epi8(x, x), _mm_unpackhi_epi8(x, x));
            carry = _mm_shuffle_epi32(high, 0xff);  // byte 15 in every lane
        }
    }
#endif
    for (; i < n; ++i) bytes[i] = std::uint8_t(bytes[i - 1] + bytes[i] - 128);
}

// Interleaves the two halves back: byte 2i of the chunk is the first half's i-th, byte
// 2i + 1 the second half's (the first half has the extra byte of an odd count).
void interleave_halves(const std::uint8_t* halves, std::uint8_t* out, std::size_t n) {
    const std::uint8_t* first = halves;
    const std::uint8_t* second = halves + (n + 1) / 2;
    std::size_t i = 0;
#if defined(__SSE2__)
    for (; i + 32 <= n; i += 32, first += 16, second += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(first));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(second));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm_unpacklo_epi8(a, b));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i + 16), _mm_unpackhi_epi8(a, b));
    }
#endif
    for (; i + 1 < n; i += 2) {
        out[i] = *first++;
        out[i + 1] = *second++;
    }
    if (n % 2) out[n - 1] = *first;
}

// The two steps above, undone: the even bytes then the odd ones, each stored as its
// difference (+128) from the byte before it in that order.
void split_and_delta(const std::uint8_t* in, std::uint8_t* halves, std::uint8_t* out, std::size_t n) {
    std::uint8_t* first = halves;
    std::uint8_t* second = halves + (n + 1) / 2;
    std::size_t i = 0;
#if defined(__SSE2__)
    const __m128i low = _mm_set1_epi16(0x00ff);
    for (; i + 32 <= n; i += 32, first += 16, second += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i + 16));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(first),
                         _mm_packus_epi16(_mm_and_si128(a, low), _mm_and_si128(b, low)));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(second),
                         _mm_packus_epi16(_mm_srli_epi16(a, 8), _mm_srli_epi16(b, 8)));
    }
#endif
    for (; i + 1 < n; i += 2) {
        *first++ = in[i];
        *second++ = in[i + 1];
    }
    if (n % 2) *first = in[n - 1];
    if (n == 0) return;
    out[0] = halves[0];
    std::size_t k = 1;
#if defined(__SSE2__)
    const __m128i bias = _mm_set1_epi8(char(-128));
    for (; k + 16 <= n; k += 16) {
        const __m128i cur = _mm_loadu_si128(reinterpret_cast<const __m128i*>(halves + k));
        const __m128i prev = _mm_loadu_si128(reinterpret_cast<const __m128i*>(halves + k - 1));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + k), _mm_add_epi8(_mm_sub_epi8(cur, prev), bias));
    }
#endif
    for (; k < n; ++k) out[k] = std::uint8_t(halves[k] - halves[k - 1] + 128);
}

}  // namespace

ZipInflater::ZipInflater() : decompressor_(libdeflate_alloc_decompressor()) {
    if (!decompressor_) throw std::bad_alloc();
}

ZipInflater::~ZipInflater() { libdeflate_free_decompressor(decompressor_); }

void ZipInflater::install(exr_decode_pipeline_t& pipe, exr_compression_t compression) {
    if (compression != EXR_COMPRESSION_ZIP && compression != EXR_COMPRESSION_ZIPS) return;
    if (!pipe.decompress_fn) return;  // nothing to decompress (OpenEXRCore reads it directly)
    pipe.decompress_fn = &ZipInflater::decompress_step;
    pipe.decoding_user_data = this;
}

bool ZipInflater::inflate(const void* packed, std::size_t packed_size, void* unpacked, std::size_t unpacked_size) {
    if (scratch_.size() < unpacked_size) scratch_.resize(unpacked_size);
    // A null actual-size pointer makes libdeflate require exactly unpacked_size bytes.
    if (libdeflate_zlib_decompress(decompressor_, packed, packed_size, scratch_.data(), unpacked_size, nullptr) !=
        LIBDEFLATE_SUCCESS)
        return false;
    undo_deltas(scratch_.data(), unpacked_size);
    interleave_halves(scratch_.data(), static_cast<std::uint8_t*>(unpacked), unpacked_size);
    return true;
}

// What OpenEXRCore's default step does for a flat chunk, with the inflate swapped: a chunk
// whose packed size equals its unpacked size was stored uncompressed.
exr_result_t ZipInflater::decompress_step(exr_decode_pipeline_t* pipe) {
    auto* self = static_cast<ZipInflater*>(pipe->decoding_user_data);
    const std::size_t packed = pipe->chunk.packed_size, unpacked = pipe->chunk.unpacked_size;
    if (packed == 0) return EXR_ERR_SUCCESS;
    if (packed == unpacked) {
        if (pipe->unpacked_buffer != pipe->packed_buffer) std::memcpy(pipe->unpacked_buffer, pipe->packed_buffer, unpacked);
        return EXR_ERR_SUCCESS;
    }
    try {
        return self->inflate(pipe->packed_buffer, packed, pipe->unpacked_buffer, unpacked) ? EXR_ERR_SUCCESS
                                                                                          : EXR_ERR_CORRUPT_CHUNK;
    } catch (const std::bad_alloc&) {
        return EXR_ERR_OUT_OF_MEMORY;
    }
}

ZipDeflater::ZipDeflater(int level) : compressor_(libdeflate_alloc_compressor(level)) {
    if (!compressor_) throw std::bad_alloc();
}

ZipDeflater::~ZipDeflater() { libdeflate_free_compressor(compressor_); }

std::size_t ZipDeflater::deflate(const void* unpacked, std::size_t n, std::vector<std::uint8_t>& packed) {
    if (scratch_.size() < 2 * n) scratch_.resize(2 * n);
    std::uint8_t* predicted = scratch_.data() + n;
    split_and_delta(static_cast<const std::uint8_t*>(unpacked), scratch_.data(), predicted, n);
    // Room for a stream one byte shorter than the raw bytes: a longer one is not kept.
    if (packed.size() < n) packed.resize(n);
    const std::size_t size = n > 1 ? libdeflate_zlib_compress(compressor_, predicted, n, packed.data(), n - 1) : 0;
    if (size > 0) return size;
    std::memcpy(packed.data(), unpacked, n);
    return n;
}

}  // namespace comp::detail

// comp — ZIP and ZIPS EXR chunks inflated by libdeflate, deflated by ISA-L or libdeflate
// (exr_zip.h). libdeflate inflates a whole buffer 2-3x faster than zlib's streaming inflate
// (and than ISA-L's, measured on 4K float chunks); an EXR chunk is a whole buffer.
#include "exr_zip.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>

#include <isa-l/igzip_lib.h>
#include <libdeflate.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "pages.h"

namespace comp::detail {
namespace {

// ZIP's predictor, undone: the chunk's bytes were split into halves (byte 2i to the first,
// 2i + 1 to the second; the first has the extra byte of an odd count) and each stored as its
// difference (+128) from the byte before it in that order, so the bytes are a running sum.
// Both halves are summed at once, the second from the first's total (one psadbw pass), so
// the two carries are independent chains and each sum goes straight to its interleaved place:
// one sweep writes the chunk's bytes, with no in-place pass over the whole chunk between.
struct HalfSums {
    const std::uint8_t* first;   // the deltas of the first half
    const std::uint8_t* second;  // those of the second
    std::uint8_t carry_first = 128, carry_second = 128;  // the sums so far (128: none yet)
};

HalfSums start_half_sums(const std::uint8_t* deltas, std::size_t n) {
    const std::size_t first_size = (n + 1) / 2;
    std::uint64_t total = 0;
    std::size_t i = 0;
#if defined(__SSE2__) && defined(__x86_64__)  // _mm_cvtsi128_si64
    __m128i acc = _mm_setzero_si128();
    for (; i + 16 <= first_size; i += 16)
        acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(deltas + i)),
                                              _mm_setzero_si128()));
    total = std::uint64_t(_mm_cvtsi128_si64(acc)) + std::uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc)));
#endif
    for (; i < first_size; ++i) total += deltas[i];
    HalfSums h{deltas, deltas + first_size};
    h.carry_second = std::uint8_t(128 + total - 128 * std::uint64_t(first_size));
    return h;
}

#if defined(__SSE2__)
// The running sum of 16 deltas after `carry` (the previous sum in every lane); carry becomes
// this block's last sum in every lane (spread by three unpacks: SSE2 has no byte shuffle).
inline __m128i sum16(const std::uint8_t* deltas, __m128i& carry) {
    __m128i x = _mm_add_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(deltas)), _mm_set1_epi8(char(-128)));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 1));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 2));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 4));
    x = _mm_add_epi8(x, _mm_slli_si128(x, 8));
    x = _mm_add_epi8(x, carry);
    const __m128i high = _mm_unpackhi_epi16(_mm_unpackhi_epi8(x, x), _mm_unpackhi_epi8(x, x));
    carry = _mm_shuffle_epi32(high, 0xff);
    return x;
}
#endif

// The next `pairs` byte pairs of the chunk (2 * pairs bytes into out), continuing h's sums.
void sum_and_interleave(HalfSums& h, std::size_t pairs, std::uint8_t* out) {
    std::size_t i = 0;
#if defined(__SSE2__)
    if (pairs >= 16) {
        __m128i a = _mm_set1_epi8(char(h.carry_first)), b = _mm_set1_epi8(char(h.carry_second));
        for (; i + 16 <= pairs; i += 16) {
            const __m128i x = sum16(h.first + i, a), y = sum16(h.second + i, b);
            _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i), _mm_unpacklo_epi8(x, y));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i + 16), _mm_unpackhi_epi8(x, y));
        }
        h.carry_first = std::uint8_t(_mm_cvtsi128_si32(a));
        h.carry_second = std::uint8_t(_mm_cvtsi128_si32(b));
    }
#endif
    for (; i < pairs; ++i) {
        out[2 * i] = h.carry_first = std::uint8_t(h.carry_first + h.first[i] - 128);
        out[2 * i + 1] = h.carry_second = std::uint8_t(h.carry_second + h.second[i] - 128);
    }
    h.first += pairs;
    h.second += pairs;
}

// The whole chunk's n bytes.
void undo_prediction(const std::uint8_t* deltas, std::uint8_t* out, std::size_t n) {
    HalfSums h = start_half_sums(deltas, n);
    sum_and_interleave(h, n / 2, out);
    if (n % 2) out[n - 1] = std::uint8_t(h.carry_first + h.first[0] - 128);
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

// A grow-only buffer per thread, shared by every inflater on it: eight readers decoding on
// two threads first-touch two chunks' worth of scratch, not sixteen (a first touch costs a
// page fault per 4 KiB, pages.h).
std::uint8_t* thread_buffer(PageBytes& buffer, std::size_t n) {
    if (buffer.size() < n) buffer = PageBytes(n);
    return buffer.data();
}

thread_local PageBytes thread_packed, thread_deltas, thread_line;

}  // namespace

ZipInflater::ZipInflater() : decompressor_(libdeflate_alloc_decompressor()) {
    if (!decompressor_) throw std::bad_alloc();
}

ZipInflater::~ZipInflater() { libdeflate_free_decompressor(decompressor_); }

void ZipInflater::install(exr_decode_pipeline_t& pipe, exr_compression_t compression) {
    const bool zip = compression == EXR_COMPRESSION_ZIP || compression == EXR_COMPRESSION_ZIPS;
    if (!zip && compression != EXR_COMPRESSION_NONE) return;
    zip_ = zip;
    written_ = false;
    nonfinite_ = -1;
    if (!pipe.unpack_and_convert_fn) return;  // OpenEXRCore reads the chunk straight into the channels
    if (zip) {
        if (!pipe.decompress_fn) return;
        pipe.decompress_fn = &ZipInflater::decompress_step;
    }
    // Core's own read step allocates a packed buffer per pipeline; a buffer Core already owns
    // (packed_alloc_size) stays in use. An uncompressed chunk is read in place (read_from) or
    // by Core's step.
    if ((zip || bytes_) && pipe.read_fn && pipe.read_fn != &ZipInflater::read_step && pipe.packed_alloc_size == 0) {
        core_read_ = pipe.read_fn;
        pipe.read_fn = &ZipInflater::read_step;
    }
    pipe.decoding_user_data = this;
    direct_ = plan_direct(pipe);
    if (direct_) {
        core_unpack_ = pipe.unpack_and_convert_fn;
        pipe.unpack_and_convert_fn = &ZipInflater::unpack_step;
    }
}

// The direct path takes chunks whose every channel is full resolution and whose wanted
// channels are copied unconverted (OpenEXRCore's unpack would only move them): then a
// line of the chunk is its channels' runs one after another, each `width` elements.
bool ZipInflater::plan_direct(const exr_decode_pipeline_t& pipe) {
#if __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
    return false;  // the file's little-endian values need swapping: OpenEXRCore's unpack does it
#endif
    runs_.clear();
    quad_ = false;
    const exr_chunk_info_t& chunk = pipe.chunk;
    if ((chunk.type != EXR_STORAGE_SCANLINE && chunk.type != EXR_STORAGE_TILED) || chunk.width < 1 || chunk.height < 1)
        return false;
    std::size_t offset = 0;
    for (int c = 0; c < pipe.channel_count; ++c) {
        const exr_coding_channel_info_t& ch = pipe.channels[c];
        if (ch.x_samples != 1 || ch.y_samples != 1 || ch.width != chunk.width || ch.height != chunk.height ||
            (ch.bytes_per_element != 2 && ch.bytes_per_element != 4))
            return false;
        const std::size_t bytes = std::size_t(ch.width) * std::size_t(ch.bytes_per_element);
        if (ch.decode_to_ptr) {
            if (ch.user_data_type != ch.data_type || ch.user_bytes_per_element != ch.bytes_per_element) return false;
            runs_.push_back({offset, bytes, ch.decode_to_ptr, ch.user_pixel_stride, ch.user_line_stride,
                             ch.bytes_per_element});
        }
        offset += bytes;
    }
    line_bytes_ = offset;
    plan_quad();
    return true;
}

// Four float runs into one interleaved buffer (R, G, B, A of an Image; the file stores them
// A, B, G, R): a line is then a 4x4 transpose at a time instead of a store per value.
void ZipInflater::plan_quad() {
    if (runs_.size() != 4) return;
    const std::uint8_t* base = runs_[0].to;
    for (const ChannelRun& r : runs_) base = std::min(base, static_cast<const std::uint8_t*>(r.to));
    for (std::size_t i = 0; i < 4; ++i) {
        const ChannelRun& r = runs_[i];
        const std::ptrdiff_t at = r.to - base;
        if (r.element != 4 || r.pixel_stride != 16 || r.line_stride != runs_[0].line_stride || at % 4 || at < 0 ||
            at > 12)
            return;
        quad_order_[at / 4] = i;
    }
    for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t j = k + 1; j < 4; ++j)
            if (quad_order_[k] == quad_order_[j]) return;
    quad_ = true;
}

// Line y of the chunk, summed and interleaved into `line`, to each wanted channel's place.
void ZipInflater::scatter_line(const std::uint8_t* line, int y) {
    if (quad_) {
        const ChannelRun& first = runs_[quad_order_[0]];
        const std::size_t width = first.bytes / 4;
        const float* in[4];
        for (std::size_t k = 0; k < 4; ++k) in[k] = reinterpret_cast<const float*>(line + runs_[quad_order_[k]].offset);
        float* out = reinterpret_cast<float*>(first.to + std::ptrdiff_t(y) * first.line_stride);
        std::size_t x = 0;
        std::int64_t bad = 0;
#if defined(__SSE2__)
        // A value is not finite when its exponent bits are all set: counted while the pixels
        // are in registers (the reader's second pass over the chunk is then not needed).
        const __m128i exponent = _mm_set1_epi32(0x7f800000);
        __m128i bad_lanes = _mm_setzero_si128();
        auto count = [&](__m128 v) {
            const __m128i e = _mm_and_si128(_mm_castps_si128(v), exponent);
            bad_lanes = _mm_sub_epi32(bad_lanes, _mm_cmpeq_epi32(e, exponent));
        };
        auto transpose = [&](auto store) {
            for (; x + 4 <= width; x += 4) {
                __m128 r0 = _mm_loadu_ps(in[0] + x), r1 = _mm_loadu_ps(in[1] + x), r2 = _mm_loadu_ps(in[2] + x),
                       r3 = _mm_loadu_ps(in[3] + x);
                _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
                store(out + 4 * x, r0), store(out + 4 * x + 4, r1), store(out + 4 * x + 8, r2), store(out + 4 * x + 12, r3);
                count(r0), count(r1), count(r2), count(r3);
            }
        };
        // Non-temporal stores where the line allows them: a band is read back only once every
        // input's band is decoded, by then out of the caches (eight 2 MB bands against a 1 MiB
        // L2), so they skip each line's read-for-ownership and leave the read window in cache
        // (the 8 x 4K chain: 12 % less CPU, 7 % faster). The fence orders them before the band
        // is handed on.
        if (reinterpret_cast<std::uintptr_t>(out) % 16 == 0) {
            transpose([](float* p, __m128 v) { _mm_stream_ps(p, v); });
            _mm_sfence();
        } else {
            transpose([](float* p, __m128 v) { _mm_storeu_ps(p, v); });
        }
        alignas(16) std::int32_t lanes[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(lanes), bad_lanes);
        bad = std::int64_t(lanes[0]) + lanes[1] + lanes[2] + lanes[3];
#endif
        for (; x < width; ++x)
            for (std::size_t k = 0; k < 4; ++k) {
                std::memcpy(out + 4 * x + k, in[k] + x, 4);
                bad += !std::isfinite(out[4 * x + k]);
            }
        nonfinite_ += bad;
        return;
    }
    for (const ChannelRun& r : runs_) {
        std::uint8_t* out = r.to + std::ptrdiff_t(y) * r.line_stride;
        const std::uint8_t* in = line + r.offset;
        if (r.pixel_stride == r.element) {
            std::memcpy(out, in, r.bytes);
        } else if (r.element == 4) {
            for (std::size_t i = 0; i < r.bytes; i += 4, out += r.pixel_stride) std::memcpy(out, in + i, 4);
        } else {
            for (std::size_t i = 0; i < r.bytes; i += 2, out += r.pixel_stride) std::memcpy(out, in + i, 2);
        }
    }
}

const std::uint8_t* ZipInflater::inflate_deltas(const void* packed, std::size_t packed_size, std::size_t unpacked_size) {
    std::uint8_t* deltas = thread_buffer(thread_deltas, unpacked_size);
    // A null actual-size pointer makes libdeflate require exactly unpacked_size bytes.
    return libdeflate_zlib_decompress(decompressor_, packed, packed_size, deltas, unpacked_size, nullptr) ==
                   LIBDEFLATE_SUCCESS
               ? deltas
               : nullptr;
}

bool ZipInflater::inflate(const void* packed, std::size_t packed_size, void* unpacked, std::size_t unpacked_size) {
    const std::uint8_t* deltas = inflate_deltas(packed, packed_size, unpacked_size);
    if (!deltas) return false;
    undo_prediction(deltas, static_cast<std::uint8_t*>(unpacked), unpacked_size);
    return true;
}

// The chunk's lines, each summed into a line buffer (near the cache) and copied from there to
// its channels' places: no chunk-sized unpacked buffer is written or read again.
bool ZipInflater::inflate_to_channels(const exr_decode_pipeline_t& pipe) {
    const std::size_t lines = std::size_t(pipe.chunk.height);
    const std::uint8_t* deltas = inflate_deltas(pipe.packed_buffer, pipe.chunk.packed_size, line_bytes_ * lines);
    if (!deltas) return false;
    HalfSums h = start_half_sums(deltas, line_bytes_ * lines);
    std::uint8_t* line = thread_buffer(thread_line, line_bytes_);
    if (quad_) nonfinite_ = 0;
    for (std::size_t y = 0; y < lines; ++y) {
        sum_and_interleave(h, line_bytes_ / 2, line);
        scatter_line(line, int(y));
    }
    return true;
}

// What OpenEXRCore's default read step does for a flat chunk, into the thread's buffer: every
// reader's pipeline on a thread shares one (eight inputs do not first-touch sixteen). Its
// packed_alloc_size stays 0, so OpenEXRCore never frees or reuses it as its own; a chunk
// stored raw is unpacked from it within the same exr_decoding_run, on the same thread.
exr_result_t ZipInflater::read_step(exr_decode_pipeline_t* pipe) {
    auto* self = static_cast<ZipInflater*>(pipe->decoding_user_data);
    if (pipe->chunk.packed_size == 0) return self->core_read_(pipe);  // Core's rules for an empty chunk
    if (pipe->unpacked_buffer == pipe->packed_buffer && pipe->unpacked_alloc_size == 0) pipe->unpacked_buffer = nullptr;
    // In place when the read window holds the chunk: OpenEXRCore only reads a packed buffer
    // (and, for a chunk stored raw, unpacks from it as its unpacked buffer).
    if (self->bytes_)
        if (const std::uint8_t* in_place = self->bytes_->view(pipe->chunk.data_offset, pipe->chunk.packed_size)) {
            pipe->packed_buffer = const_cast<std::uint8_t*>(in_place);
            pipe->packed_alloc_size = 0;
            return EXR_ERR_SUCCESS;
        }
    if (!self->zip_) return self->core_read_(pipe);  // an uncompressed part: Core's own read
    try {
        pipe->packed_buffer = thread_buffer(thread_packed, std::size_t(pipe->chunk.packed_size));
    } catch (const std::bad_alloc&) {
        return EXR_ERR_OUT_OF_MEMORY;
    }
    pipe->packed_alloc_size = 0;
    return exr_read_chunk(pipe->context, pipe->part_index, &pipe->chunk, pipe->packed_buffer);
}

// What OpenEXRCore's default step does for a flat chunk, with the inflate swapped: a chunk
// whose packed size equals its unpacked size was stored uncompressed.
exr_result_t ZipInflater::decompress_step(exr_decode_pipeline_t* pipe) {
    auto* self = static_cast<ZipInflater*>(pipe->decoding_user_data);
    self->written_ = false;
    const std::size_t packed = pipe->chunk.packed_size, unpacked = pipe->chunk.unpacked_size;
    if (packed == 0) return EXR_ERR_SUCCESS;
    if (packed == unpacked) {
        if (pipe->unpacked_buffer != pipe->packed_buffer) std::memcpy(pipe->unpacked_buffer, pipe->packed_buffer, unpacked);
        return EXR_ERR_SUCCESS;
    }
    try {
        // Every channel's lines are whole 2- or 4-byte elements, so a planned line has an even
        // size; a chunk whose declared size is not its lines' is left to the general path.
        if (self->direct_ && unpacked == self->line_bytes_ * std::size_t(pipe->chunk.height)) {
            self->written_ = self->inflate_to_channels(*pipe);
            return self->written_ ? EXR_ERR_SUCCESS : EXR_ERR_CORRUPT_CHUNK;
        }
        return self->inflate(pipe->packed_buffer, packed, pipe->unpacked_buffer, unpacked) ? EXR_ERR_SUCCESS
                                                                                          : EXR_ERR_CORRUPT_CHUNK;
    } catch (const std::bad_alloc&) {
        return EXR_ERR_OUT_OF_MEMORY;
    }
}

// After decompress_step: nothing to do when it wrote the channels itself. A chunk whose bytes
// are stored raw (every chunk of an uncompressed part, OpenEXRCore's unpacked buffer being
// its packed one) is the planned lines as they lie: copied to the channels the same way,
// line by line (OpenEXRCore's generic unpack moves one value at a time). Anything else goes
// to OpenEXRCore's own unpack.
exr_result_t ZipInflater::unpack_step(exr_decode_pipeline_t* pipe) {
    auto* self = static_cast<ZipInflater*>(pipe->decoding_user_data);
    if (self->written_) return EXR_ERR_SUCCESS;
    const std::size_t lines = std::size_t(pipe->chunk.height);
    if (pipe->unpacked_buffer && pipe->chunk.unpacked_size == self->line_bytes_ * lines) {
        const auto* bytes = static_cast<const std::uint8_t*>(pipe->unpacked_buffer);
        if (self->quad_) self->nonfinite_ = 0;
        for (std::size_t y = 0; y < lines; ++y) self->scatter_line(bytes + y * self->line_bytes_, int(y));
        return EXR_ERR_SUCCESS;
    }
    return self->core_unpack_ ? self->core_unpack_(pipe) : EXR_ERR_SUCCESS;
}

// ISA-L's level when none is asked for, chosen on the 8 x 4K chain's float output (132.7 MB
// of chunks; tests/bench/results.md, "Fifth session"): level 2 makes 92.24 MB, level 1 94.47 MB
// in the same time, level 3 91.75 MB in 1.4x the time, libdeflate's level 4 89.98 MB in 3.9x.
constexpr int isal_level = 2;
constexpr std::size_t isal_level_buf_size = ISAL_DEF_LVL2_DEFAULT;

ZipDeflater::ZipDeflater(std::optional<int> libdeflate_level) {
    if (libdeflate_level) {
        compressor_ = libdeflate_alloc_compressor(*libdeflate_level);
        if (!compressor_) throw std::bad_alloc();
    } else {
        isal_ = std::make_unique<isal_zstream>();
        isal_level_buf_.resize(isal_level_buf_size);
    }
}

ZipDeflater::~ZipDeflater() { libdeflate_free_compressor(compressor_); }

// At most n - 1 bytes of zlib stream into out; 0 when it would not fit (then the chunk is
// stored raw). ISA-L's lengths are 32-bit: a larger chunk is stored raw too (OpenEXRCore
// refuses a chunk over 2 GiB either way).
std::size_t ZipDeflater::deflate_isal(const std::uint8_t* predicted, std::size_t n, std::uint8_t* out) {
    if (n > std::numeric_limits<std::uint32_t>::max()) return 0;
    isal_zstream& s = *isal_;
    isal_deflate_stateless_init(&s);
    s.level = isal_level;
    s.level_buf = isal_level_buf_.data();
    s.level_buf_size = std::uint32_t(isal_level_buf_.size());
    s.gzip_flag = IGZIP_ZLIB;
    s.next_in = const_cast<std::uint8_t*>(predicted);  // ISA-L's pointer is not const; it only reads
    s.avail_in = std::uint32_t(n);
    s.next_out = out;
    s.avail_out = std::uint32_t(n - 1);
    s.end_of_stream = 1;
    s.flush = NO_FLUSH;
    const int rv = isal_deflate_stateless(&s);
    if (rv == STATELESS_OVERFLOW) return 0;  // larger than the raw bytes: not kept
    if (rv != COMP_OK || s.avail_in != 0 || s.total_out == 0 || s.total_out > n - 1)
        throw std::runtime_error("ISA-L's deflate failed (code " + std::to_string(rv) + ")");
    return s.total_out;
}

std::size_t ZipDeflater::deflate(const void* unpacked, std::size_t n, std::vector<std::uint8_t>& packed) {
    if (scratch_.size() < 2 * n) scratch_.resize(2 * n);
    std::uint8_t* predicted = scratch_.data() + n;
    split_and_delta(static_cast<const std::uint8_t*>(unpacked), scratch_.data(), predicted, n);
    // Room for a stream one byte shorter than the raw bytes: a longer one is not kept.
    if (packed.size() < n) packed.resize(n);
    std::size_t size = 0;
    if (n > 1)
        size = compressor_ ? libdeflate_zlib_compress(compressor_, predicted, n, packed.data(), n - 1)
                           : deflate_isal(predicted, n, packed.data());
    if (size > 0) return size;
    std::memcpy(packed.data(), unpacked, n);
    return n;
}

}  // namespace comp::detail

// comp — ZIP and ZIPS EXR output: OpenEXRCore's encode pipeline with ISA-L's or libdeflate's
// deflate (exr_write_zip.h).
#include "exr_write_zip.h"

#include <ImfGenericOutputFile.h>
#include <ImfStdIO.h>
#include <openexr.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "comp/error.h"
#include "exr_core_error.h"
#include "exr_zip.h"

namespace comp::exr {
namespace {

// OpenEXR's magic number and version field (the flags its header needs, such as long
// names) are written by a protected member of the C++ output files.
struct VersionField : Imf::GenericOutputFile {
    static void write(Imf::OStream& os, const Imf::Header& header) {
        VersionField().writeMagicNumberAndVersionField(os, header);
    }
};

// The header as OpenEXR writes it, to be read back by OpenEXRCore from memory.
struct SerializedHeader {
    std::string bytes;

    static int64_t size(exr_const_context_t, void* self) {
        return int64_t(static_cast<SerializedHeader*>(self)->bytes.size());
    }
    static int64_t read(exr_const_context_t, void* self, void* buffer, uint64_t sz, uint64_t offset,
                        exr_stream_error_func_ptr_t) {
        const std::string& b = static_cast<SerializedHeader*>(self)->bytes;
        if (offset >= b.size()) return 0;
        const uint64_t n = std::min<uint64_t>(sz, b.size() - offset);
        std::memcpy(buffer, b.data() + offset, n);
        return int64_t(n);
    }
};

int64_t write_to_file(exr_const_context_t ctx, void* file, const void* buffer, uint64_t sz, uint64_t offset,
                      exr_stream_error_func_ptr_t error_cb) {
    auto& f = *static_cast<detail::AtomicFile*>(file);
    if ((f.tell() == offset || f.seek(offset)) && f.write(buffer, sz)) return int64_t(sz);
    error_cb(ctx, EXR_ERR_WRITE_IO, "%s", std::strerror(f.error()));
    return -1;
}

exr_result_t write_nothing(exr_encode_pipeline_t*) { return EXR_ERR_SUCCESS; }

// A chunk on its way to the file: packed by OpenEXRCore on the calling thread, deflated by
// a task while the caller goes on (reading and compositing the next band), written in order.
struct Token {
    exr_chunk_info_t cinfo{};
    std::vector<std::uint8_t> packed;  // the chunk's bytes as OpenEXRCore packed them
    std::vector<std::uint8_t> bytes;   // as the file stores them (ZipDeflater::deflate)
    std::size_t size = 0;
};

// The calling thread's encoding state: OpenEXRCore's pipeline (its packed buffer reused from
// chunk to chunk), whose compress step only keeps the packed bytes for the deflate task.
struct Encoder {
    exr_const_context_t ctx;
    exr_encode_pipeline_t pipe{};
    bool initialized = false;
    Token* token = nullptr;  // where compress() puts the chunk
    explicit Encoder(exr_const_context_t c) : ctx(c) {}
    ~Encoder() {
        if (initialized) exr_encoding_destroy(ctx, &pipe);
    }
    static exr_result_t compress(exr_encode_pipeline_t* pipe) {
        auto* self = static_cast<Encoder*>(pipe->encoding_user_data);
        try {
            const auto* packed = static_cast<const std::uint8_t*>(pipe->packed_buffer);
            self->token->packed.assign(packed, packed + pipe->packed_bytes);
        } catch (const std::bad_alloc&) {
            return EXR_ERR_OUT_OF_MEMORY;
        }
        pipe->compressed_bytes = pipe->packed_bytes;
        return EXR_ERR_SUCCESS;
    }
};

// One write_chunks call's chunks, deflating while the caller goes on. Two alternate: a call
// writes the previous call's (waiting for what is left of their deflate) and fills the other.
struct Batch {
    std::vector<Token> tokens;  // kept from call to call: no fresh chunk buffers per band
    std::size_t used = 0;
    tbb::task_group deflating;
    bool pending = false;  // deflate tasks were started and their chunks not written yet
};

// A pointer moved by a byte count that may take it outside its buffer (OpenEXR's slice
// addressing), computed on integers.
const std::uint8_t* moved(const char* base, std::int64_t bytes) {
    return reinterpret_cast<const std::uint8_t*>(reinterpret_cast<std::intptr_t>(base) + std::intptr_t(bytes));
}

}  // namespace

struct ZipChunkWriter::State {
    detail::AtomicFile* file;
    exr_context_t ctx = nullptr;
    std::optional<int> level;  // libdeflate's; none: ISA-L's (exr_zip.h)
    int x0, y0, y1, width;  // the data window, half-open in y
    int lines;              // scanlines per chunk
    int next_y;
    std::unique_ptr<Encoder> encoder;
    tbb::enumerable_thread_specific<std::unique_ptr<detail::ZipDeflater>> deflaters;
    Batch batches[2];
    int filling = 0;  // the batch the next write_chunks fills
    // Rows of a chunk not yet complete, one plane per channel, and the slices over them.
    std::vector<std::vector<char>> staged;
    Imf::FrameBuffer staged_fb;
    int staged_from = 0, staged_to = 0;  // the rows held: [staged_from, staged_to)

    ~State() {
        for (Batch& b : batches) {  // no task may outlive the tokens it deflates
            try {
                b.deflating.wait();
            } catch (...) {  // the error was or will not be reported: the file is not committed
            }
        }
        encoder.reset();  // before the context it points into
        if (ctx) exr_finish(&ctx);
    }
    [[noreturn]] void fail(const std::string& what, exr_result_t rv) const {
        throw IoError(file->target(), "cannot write EXR: " + what + ": " + core_error(rv));
    }
    int chunk_end(int y) const {  // in 64 bits: a window may end near INT32_MAX
        const std::int64_t end = std::int64_t(y0) + ((std::int64_t(y) - y0) / lines + 1) * lines;
        return int(std::min<std::int64_t>(y1, end));
    }
    void encode(Encoder& e, Token& t, const Imf::FrameBuffer& fb) const;
    void write_chunks(const Imf::FrameBuffer& fb, int from, int to);
    void write_batch(Batch& b);
    void stage(const Imf::FrameBuffer& fb, int from, int to);
};

// Points the thread's pipeline at fb's rows of t's chunk and runs it: OpenEXRCore packs the
// channels, compress() deflates them into t; writing waits for the in-order stage.
void ZipChunkWriter::State::encode(Encoder& e, Token& t, const Imf::FrameBuffer& fb) const {
    exr_encode_pipeline_t& pipe = e.pipe;
    exr_result_t rv = e.initialized ? exr_encoding_update(ctx, 0, &t.cinfo, &pipe)
                                    : exr_encoding_initialize(ctx, 0, &t.cinfo, &pipe);
    if (rv != EXR_ERR_SUCCESS) fail("chunk at row " + std::to_string(t.cinfo.start_y), rv);
    e.initialized = true;
    for (int c = 0; c < pipe.channel_count; ++c) {
        exr_coding_channel_info_t& ch = pipe.channels[c];
        const Imf::Slice* slice = fb.findSlice(ch.channel_name);
        if (!slice) throw IoError(file->target(), std::string("EXR writer: no pixels for channel ") + ch.channel_name);
        ch.user_data_type = slice->type == Imf::HALF ? EXR_PIXEL_HALF : slice->type == Imf::FLOAT ? EXR_PIXEL_FLOAT
                                                                                                 : EXR_PIXEL_UINT;
        ch.user_bytes_per_element = slice->type == Imf::HALF ? 2 : 4;
        ch.user_pixel_stride = int32_t(slice->xStride);
        ch.user_line_stride = int32_t(slice->yStride);
        ch.encode_from_ptr = moved(slice->base, std::int64_t(x0) * std::int64_t(slice->xStride) +
                                                    std::int64_t(t.cinfo.start_y) * std::int64_t(slice->yStride));
    }
    // Chosen for every chunk: the packing routine depends on the strides just set.
    rv = exr_encoding_choose_default_routines(ctx, 0, &pipe);
    if (rv != EXR_ERR_SUCCESS) fail("chunk at row " + std::to_string(t.cinfo.start_y), rv);
    pipe.compress_fn = &Encoder::compress;
    pipe.yield_until_ready_fn = nullptr;
    pipe.write_fn = &write_nothing;
    pipe.encoding_user_data = &e;
    e.token = &t;
    rv = exr_encoding_run(ctx, 0, &pipe);
    if (rv != EXR_ERR_SUCCESS) fail("chunk at row " + std::to_string(t.cinfo.start_y), rv);
}

// Whole chunks [from, to) from fb: packed here, in order (fb's rows may change once this
// returns), and deflated by tasks on the pool while the caller reads and composites the next
// band; the previous call's chunks are written first, so the file's chunks stay in order.
void ZipChunkWriter::State::write_chunks(const Imf::FrameBuffer& fb, int from, int to) {
    write_batch(batches[1 - filling]);
    Batch& b = batches[filling];
    filling = 1 - filling;
    b.used = 0;
    if (!encoder) encoder = std::make_unique<Encoder>(ctx);
    for (int y = from; y < to; y = chunk_end(y)) {
        if (b.used == b.tokens.size()) b.tokens.emplace_back();
        Token& t = b.tokens[b.used++];
        const exr_result_t rv = exr_write_scanline_chunk_info(ctx, 0, y, &t.cinfo);
        if (rv != EXR_ERR_SUCCESS) fail("chunk at row " + std::to_string(y), rv);
        encode(*encoder, t, fb);
    }
    b.pending = true;
    for (std::size_t i = 0; i < b.used; ++i) {
        Token* t = &b.tokens[i];
        b.deflating.run([this, t] {
            auto& d = deflaters.local();
            if (!d) d = std::make_unique<detail::ZipDeflater>(level);
            t->size = d->deflate(t->packed.data(), t->packed.size(), t->bytes);
        });
    }
}

// Waits for b's deflate tasks (rethrowing a task's error) and writes its chunks in order.
void ZipChunkWriter::State::write_batch(Batch& b) {
    if (!b.pending) return;
    b.pending = false;
    b.deflating.wait();
    for (std::size_t i = 0; i < b.used; ++i) {
        const Token& t = b.tokens[i];
        const exr_result_t rv = exr_write_scanline_chunk(ctx, 0, t.cinfo.start_y, t.bytes.data(), t.size);
        if (rv != EXR_ERR_SUCCESS) fail("chunk at row " + std::to_string(t.cinfo.start_y), rv);
    }
}

// Copies fb's rows [from, to), which lie in one chunk, beside the rows of it already held.
void ZipChunkWriter::State::stage(const Imf::FrameBuffer& fb, int from, int to) {
    if (staged_from == staged_to) {  // a new chunk: one plane per slice, as fb has them
        staged_from = staged_to = from;
        staged.clear();
        staged_fb = Imf::FrameBuffer();
        for (auto it = fb.begin(); it != fb.end(); ++it) {
            const std::size_t elem = it.slice().type == Imf::HALF ? 2 : 4;
            const std::size_t row = elem * std::size_t(width);
            staged.emplace_back(row * std::size_t(lines));
            const std::intptr_t base = reinterpret_cast<std::intptr_t>(staged.back().data()) -
                                       std::intptr_t(x0) * std::intptr_t(elem) - std::intptr_t(from) * std::intptr_t(row);
            staged_fb.insert(it.name(), Imf::Slice(it.slice().type, reinterpret_cast<char*>(base), elem, row));
        }
    }
    auto plane = staged.begin();
    for (auto it = fb.begin(); it != fb.end(); ++it, ++plane) {
        const Imf::Slice& src = it.slice();
        const std::size_t elem = src.type == Imf::HALF ? 2 : 4;
        const std::size_t row = elem * std::size_t(width);
        for (int y = from; y < to; ++y) {
            char* out = plane->data() + std::size_t(y - staged_from) * row;
            const std::uint8_t* in = moved(src.base, std::int64_t(x0) * std::int64_t(src.xStride) +
                                                         std::int64_t(y) * std::int64_t(src.yStride));
            if (src.xStride == elem) {
                std::memcpy(out, in, row);
            } else {
                for (int x = 0; x < width; ++x) std::memcpy(out + std::size_t(x) * elem, in + std::size_t(x) * src.xStride, elem);
            }
        }
    }
    staged_to = to;
}

ZipChunkWriter::ZipChunkWriter(detail::AtomicFile& file, const Imf::Header& header, std::optional<int> level)
    : s_(std::make_unique<State>()) {
    State& s = *s_;
    s.file = &file;
    s.level = level;
    const Imath::Box2i& dw = header.dataWindow();
    s.x0 = dw.min.x;
    s.y0 = s.next_y = dw.min.y;
    s.y1 = dw.max.y + 1;
    s.width = dw.max.x - dw.min.x + 1;
    s.lines = header.compression() == Imf::ZIP_COMPRESSION ? 16 : 1;
    SerializedHeader serialized;
    try {
        header.sanityCheck();
        Imf::StdOSStream os;
        VersionField::write(os, header);
        header.writeTo(os);
        serialized.bytes = os.str();
    } catch (const std::exception& e) {
        throw IoError(file.target(), std::string("cannot write EXR: ") + e.what());
    }
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &remember_core_error;
    init.user_data = &serialized;
    init.read_fn = &SerializedHeader::read;
    init.size_fn = &SerializedHeader::size;
    exr_context_t source = nullptr;
    exr_result_t rv = exr_start_read(&source, file.target().c_str(), &init);
    if (rv != EXR_ERR_SUCCESS) s.fail("reading back its header", rv);
    init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = &remember_core_error;
    init.user_data = &file;
    init.write_fn = &write_to_file;
    int part = 0;
    rv = exr_start_write(&s.ctx, file.target().c_str(), EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS) rv = exr_add_part(s.ctx, nullptr, EXR_STORAGE_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS) rv = exr_copy_unset_attributes(s.ctx, part, source, 0);
    exr_finish(&source);
    if (rv == EXR_ERR_SUCCESS) rv = exr_write_header(s.ctx);
    if (rv != EXR_ERR_SUCCESS) s.fail("header", rv);
}

ZipChunkWriter::~ZipChunkWriter() = default;

void ZipChunkWriter::write_pixels(const Imf::FrameBuffer& fb, int y0, int rows) {
    State& s = *s_;
    if (y0 != s.next_y || rows < 0 || rows > s.y1 - y0)
        throw IoError(s.file->target(), "EXR writer: rows " + std::to_string(y0) + " to " + std::to_string(y0 + rows) +
                                            " are not the next ones (row " + std::to_string(s.next_y) + ")");
    int y = y0;
    const int end = y0 + rows;
    if (s.staged_from != s.staged_to && y < end) {  // finish the chunk begun by an earlier call
        const int to = std::min(end, s.chunk_end(s.staged_from));
        s.stage(fb, y, to);
        y = to;
        if (s.staged_to == s.chunk_end(s.staged_from)) {
            s.write_chunks(s.staged_fb, s.staged_from, s.staged_to);
            s.staged_from = s.staged_to = 0;
        }
    }
    int whole = y;  // the end of the last whole chunk in [y, end)
    while (whole < end && s.chunk_end(whole) <= end) whole = s.chunk_end(whole);
    if (whole > y) s.write_chunks(fb, y, whole);
    if (whole < end) s.stage(fb, whole, end);
    s.next_y = end;
}

void ZipChunkWriter::finish() {
    State& s = *s_;
    if (s.next_y != s.y1)
        throw IoError(s.file->target(), "EXR writer: rows " + std::to_string(s.next_y) + " to " +
                                            std::to_string(s.y1) + " were never written");
    s.write_batch(s.batches[1 - s.filling]);  // the last call's chunks
    s.encoder.reset();
    const exr_result_t rv = exr_finish(&s.ctx);  // writes the offset table
    s.ctx = nullptr;
    if (rv != EXR_ERR_SUCCESS) s.fail("offset table", rv);
}

}  // namespace comp::exr

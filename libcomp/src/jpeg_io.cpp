// comp — JPEG through libjpeg-turbo's libjpeg API, by rows (codec8.h says what this path takes).
//
// The source decodes the rows each band asks for and keeps one row of 8-bit samples; the
// writer compresses each row as it arrives. So a JPEG input or output costs a few rows of
// memory, not its whole frame (a progressive file still needs libjpeg's whole-image
// coefficient buffers, which the memory budget bounds). Settings are libjpeg's accurate
// ones, which OpenImageIO and vips use too: the integer DCT (JDCT_ISLOW) both ways and smooth
// ("fancy") upsampling on reading.
#include <csetjmp>
#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <vector>

#include <jpeglib.h>  // after <cstddef> and <cstdio>, which it needs and does not include

#include "codec8.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "pages.h"

namespace comp::detail {
namespace {

// libjpeg reports a fatal error through error_exit, which must not return: comp's jumps back
// to the guarded() call that made it, which throws an IoError naming the file. A warning
// (corrupt data libjpeg would paper over, a truncated file) is fatal too: no made-up pixels.
struct ErrorManager {
    jpeg_error_mgr mgr;  // first, so libjpeg's pointer to it is a pointer to this
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX] = {};
};

extern "C" void jpeg_fail(j_common_ptr c) {
    auto* e = reinterpret_cast<ErrorManager*>(c->err);
    c->err->format_message(c, e->message);
    std::longjmp(e->jump, 1);
}

extern "C" void jpeg_message(j_common_ptr c, int level) {
    if (level < 0) jpeg_fail(c);  // -1: a warning; 0 and up: trace messages, ignored
}

jpeg_error_mgr* install_errors(ErrorManager& e) {
    jpeg_std_error(&e.mgr);
    e.mgr.error_exit = &jpeg_fail;
    e.mgr.emit_message = &jpeg_message;
    return &e.mgr;
}

// Runs f, a call into libjpeg that may jump back here; f must own nothing with a destructor
// (the jump skips them). Throws IoError(path, what + libjpeg's message) when it jumped.
template <class F>
void guarded(ErrorManager& e, const std::string& path, const char* what, F&& f) {
    if (setjmp(e.jump) == 0) {
        f();
        return;
    }
    throw IoError(path, std::string("JPEG: ") + what + ": " + e.message);
}

// libjpeg's decoder and encoder state, destroyed with their holder, so that a constructor
// that throws after them (a bad header) leaks nothing.
struct Decompress {
    ErrorManager errors;
    jpeg_decompress_struct info{};
    explicit Decompress(const std::string& path) {
        info.err = install_errors(errors);
        guarded(errors, path, "cannot start the decoder", [&] { jpeg_create_decompress(&info); });
    }
    ~Decompress() { jpeg_destroy_decompress(&info); }
    Decompress(const Decompress&) = delete;
    Decompress& operator=(const Decompress&) = delete;
};

struct Compress {
    ErrorManager errors;
    jpeg_compress_struct info{};
    explicit Compress(const std::string& path) {
        info.err = install_errors(errors);
        guarded(errors, path, "cannot start the encoder", [&] { jpeg_create_compress(&info); });
    }
    ~Compress() { jpeg_destroy_compress(&info); }
    Compress(const Compress&) = delete;
    Compress& operator=(const Compress&) = delete;
};

PageBytes file_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw IoError(path, "cannot open: " + std::string(std::strerror(errno)));
    const std::streamoff size = in.tellg();
    reserve_memory(std::size_t(size), "the JPEG file " + path);
    PageBytes bytes(static_cast<std::size_t>(size));
    in.seekg(0);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) throw IoError(path, "cannot read the file");
    return bytes;
}

class JpegSource : public BandSource {
  public:
    // Reads the header; the pixels are decoded band by band as read() asks for them.
    JpegSource(std::string path, PageBytes bytes)
        : path_(std::move(path)), bytes_(std::move(bytes)), jpeg_(path_), errors_(jpeg_.errors), info_(jpeg_.info) {
        guarded(errors_, path_, "cannot read the header", [&] {
            jpeg_mem_src(&info_, bytes_.data(), bytes_.size());
            jpeg_read_header(&info_, TRUE);
        });
    }

    // CMYK and YCCK files are left to OpenImageIO.
    bool takes() const { return info_.jpeg_color_space != JCS_CMYK && info_.jpeg_color_space != JCS_YCCK; }
    int width() const { return int(info_.image_width); }
    int height() const { return int(info_.image_height); }
    int channels() const { return info_.jpeg_color_space == JCS_GRAYSCALE ? 1 : 3; }

    // Called once the header is known to be one comp takes, before the first read().
    void prepare(const std::string& colorspace) {
        decoder_.emplace(colorspace, 8);
        data_ = Box{0, 0, width(), height()};
        info_.out_color_space = channels() == 1 ? JCS_GRAYSCALE : JCS_RGB;
        info_.dct_method = JDCT_ISLOW;
        info_.do_fancy_upsampling = TRUE;
        info_.mem->max_memory_to_use = long(std::min<std::size_t>(memory_budget(), std::size_t(LONG_MAX)));
        row_.resize(std::size_t(width()) * channels());
    }

    Box display() const override { return data_; }
    Box data() const override { return data_; }
    void read(Image& band) override {
        if (!started_) {
            guarded(errors_, path_, "cannot decode", [&] { jpeg_start_decompress(&info_); });
            started_ = true;
        }
        for (int y = band.data().y0; y < band.data().y1; ++y) {
            if (y < next_) throw Error("JpegSource: rows must be read in increasing order");
            while (next_ <= y) decode_next();
            decoder_->decode(row_.data(), channels(), std::size_t(data_.width()), band.row(y));
        }
    }
    std::size_t resident_bytes() const override { return bytes_.size() + row_.size(); }
    const ExactValues* exact_values() const override { return decoder_ ? decoder_->exact_values() : nullptr; }

  private:
    void decode_next() {
        guarded(errors_, path_, "cannot decode", [&] {
            JSAMPROW row = row_.data();
            if (jpeg_read_scanlines(&info_, &row, 1) != 1) {  // cannot happen from memory, but never trust it
                std::snprintf(errors_.message, sizeof errors_.message, "row %d is missing", next_);
                std::longjmp(errors_.jump, 1);
            }
            // After the last row, the rest of the file up to its end marker.
            if (info_.output_scanline == info_.output_height) jpeg_finish_decompress(&info_);
        });
        ++next_;
    }

    std::string path_;
    PageBytes bytes_;  // the file, which libjpeg reads from memory
    Decompress jpeg_;
    ErrorManager& errors_;
    jpeg_decompress_struct& info_;
    bool started_ = false;
    Box data_;
    int next_ = 0;  // the next row libjpeg gives
    std::vector<unsigned char> row_;
    std::optional<SampleDecoder> decoder_;
};

int subsampling(const OutputPlan& plan) {
    if (plan.subsampling.empty() || plan.subsampling == "420") return 2;
    if (plan.subsampling == "422") return 1;
    if (plan.subsampling == "444") return 0;
    throw IoError(plan.path, "unknown JPEG subsampling '" + plan.subsampling + "' (known: 444, 422, 420)");
}

// libjpeg's output into the AtomicFile, through a buffer; a failed write is the AtomicFile's
// to remember, and its commit() refuses the file.
struct Destination {
    jpeg_destination_mgr mgr;  // first, so libjpeg's pointer to it is a pointer to this
    AtomicFile* file;
    unsigned char buffer[1 << 16];
};

extern "C" void destination_start(j_compress_ptr c) {
    auto* d = reinterpret_cast<Destination*>(c->dest);
    d->mgr.next_output_byte = d->buffer;
    d->mgr.free_in_buffer = sizeof d->buffer;
}

extern "C" boolean destination_flush(j_compress_ptr c) {
    auto* d = reinterpret_cast<Destination*>(c->dest);
    d->file->write(d->buffer, sizeof d->buffer);  // all of it: libjpeg calls this when it is full
    destination_start(c);
    return TRUE;
}

extern "C" void destination_end(j_compress_ptr c) {
    auto* d = reinterpret_cast<Destination*>(c->dest);
    d->file->write(d->buffer, sizeof d->buffer - d->mgr.free_in_buffer);
}

class JpegWriter : public RowWriter {
  public:
    JpegWriter(const OutputPlan& plan, const Box& frame, AtomicFile& file)
        : path_(plan.path), jpeg_(path_), errors_(jpeg_.errors), info_(jpeg_.info) {
        if (plan.type != DataType::UInt8) throw IoError(path_, "JPEG stores 8-bit values; use data type uint8");
        if (plan.quality < 1 || plan.quality > 100)
            throw IoError(path_, "JPEG quality " + std::to_string(plan.quality) + " is not between 1 and 100");
        const int sub = subsampling(plan);
        dest_ = std::make_unique<Destination>();
        dest_->mgr.init_destination = &destination_start;
        dest_->mgr.empty_output_buffer = &destination_flush;
        dest_->mgr.term_destination = &destination_end;
        dest_->file = &file;
        guarded(errors_, path_, "cannot start the encoder", [&] {
            info_.dest = &dest_->mgr;
            info_.image_width = JDIMENSION(frame.width());
            info_.image_height = JDIMENSION(frame.height());
            info_.input_components = 3;
            info_.in_color_space = JCS_RGB;
            jpeg_set_defaults(&info_);
            jpeg_set_quality(&info_, plan.quality, TRUE);
            info_.dct_method = JDCT_ISLOW;
            // Luma at full size; chroma halved across (422) or both ways (420).
            info_.comp_info[0].h_samp_factor = sub >= 1 ? 2 : 1;
            info_.comp_info[0].v_samp_factor = sub == 2 ? 2 : 1;
            for (int c = 1; c < 3; ++c) info_.comp_info[c].h_samp_factor = info_.comp_info[c].v_samp_factor = 1;
            jpeg_start_compress(&info_, TRUE);
        });
    }
    void write_row(const void* samples) override {
        guarded(errors_, path_, "cannot encode", [&] {
            JSAMPROW row = static_cast<JSAMPROW>(const_cast<void*>(samples));
            jpeg_write_scanlines(&info_, &row, 1);
        });
    }
    void finish() override {
        if (info_.next_scanline != info_.image_height)
            throw IoError(path_, "JPEG writer: the frame's rows were not all written");
        guarded(errors_, path_, "cannot finish encoding", [&] { jpeg_finish_compress(&info_); });
    }

  private:
    std::string path_;
    Compress jpeg_;
    ErrorManager& errors_;
    jpeg_compress_struct& info_;
    std::unique_ptr<Destination> dest_;
};

}  // namespace

std::unique_ptr<BandSource> open_jpeg_source(const std::string& path, const ReadOptions& options,
                                             ReadReport* report) {
    auto source = std::make_unique<JpegSource>(path, file_bytes(path));
    if (!source->takes()) return nullptr;  // OpenImageIO reads those
    const int width = source->width(), height = source->height(), channels = source->channels();
    // The declared frame, held to the budget as if decoded whole (libjpeg allocates that much
    // for a progressive file; a small file must not claim gigabytes either way).
    const std::string what = "a " + std::to_string(width) + " x " + std::to_string(height) + " JPEG";
    reserve_memory(checked_mul(checked_mul(std::size_t(width), std::size_t(height), what), std::size_t(channels), what),
                   what);
    const std::string colorspace = colorspace_for(path, options.colorspace, false);
    source->prepare(colorspace);
    if (report) {
        *report = ReadReport{};
        report->channels = channels == 1 ? std::vector<std::string>{"Y"} : std::vector<std::string>{"R", "G", "B"};
        report->colorspace = colorspace;
        report->colour_channels = channels;
        report->data_type = "uint8";
    }
    return source;
}

std::unique_ptr<RowWriter> open_jpeg_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file) {
    return std::make_unique<JpegWriter>(plan, frame, file);
}

}  // namespace comp::detail

// comp — PNG through libspng, row by row (codec8.h says what this path takes and why).
#include <spng.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "codec8.h"
#include "color.h"
#include "comp/error.h"
#include "comp/limits.h"

namespace comp::detail {
namespace {

struct SpngFree {
    void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};
struct FileClose {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using SpngPtr = std::unique_ptr<spng_ctx, SpngFree>;

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
    throw IoError(path, "PNG: " + what + ": " + spng_strerror(err));
}

// The largest chunk comp accepts, and the ancillary chunks it caches in all (text, ICC
// profiles, ...): a file cannot make libspng hold more than this besides a row.
constexpr std::size_t max_chunk_bytes = std::size_t(64) << 20;

class PngSource : public BandSource {
  public:
    PngSource(std::string path, std::unique_ptr<std::FILE, FileClose> file, SpngPtr ctx, const spng_ihdr& ihdr,
              int channels, const std::string& colorspace)
        : path_(std::move(path)),
          file_(std::move(file)),
          ctx_(std::move(ctx)),
          data_{0, 0, int(ihdr.width), int(ihdr.height)},
          channels_(channels),
          decoder_(colorspace, ihdr.bit_depth),
          row_(std::size_t(ihdr.width) * channels * (ihdr.bit_depth / 8)) {}
    Box display() const override { return data_; }
    Box data() const override { return data_; }
    void read(Image& band) override {
        const Box& b = band.data();
        for (int y = b.y0; y < b.y1; ++y) {
            if (y < next_) throw Error("PngSource: rows must be read in increasing order");
            while (next_ <= y) decode_next();
            decoder_.decode(row_.data(), channels_, std::size_t(data_.width()), band.row(y));
        }
    }
    std::size_t resident_bytes() const override { return row_.size(); }
    const ExactValues* exact_values() const override { return decoder_.exact_values(); }

  private:
    void decode_next() {
        // Started on the first row, so a whole-image read checks the image's size first.
        if (next_ == 0)
            if (int err = spng_decode_image(ctx_.get(), nullptr, 0, SPNG_FMT_PNG, SPNG_DECODE_PROGRESSIVE))
                fail(path_, "cannot start decoding", err);
        const int err = spng_decode_row(ctx_.get(), row_.data(), row_.size());
        if (err != 0 && !(err == SPNG_EOI && next_ == data_.y1 - 1))
            fail(path_, "cannot decode row " + std::to_string(next_), err);
        // After the last row, the rest of the file: the last data chunk's CRC, the end.
        if (err == SPNG_EOI)
            if (int end = spng_decode_chunks(ctx_.get())) fail(path_, "after the last row", end);
        ++next_;
    }

    std::string path_;
    std::unique_ptr<std::FILE, FileClose> file_;
    SpngPtr ctx_;
    Box data_;
    int channels_;
    SampleDecoder decoder_;
    std::vector<std::uint8_t> row_;
    int next_ = 0;
};

// A chunk getter's answer: present, absent, or the chunks before the image are broken.
bool has_chunk(const std::string& path, int err) {
    if (err == 0) return true;
    if (err == SPNG_ECHUNKAVAIL) return false;
    fail(path, "cannot read the chunks before the image", err);
}

// Samples per pixel for the colour types this path decodes in the file's own layout.
int channels_of(int color_type) {
    switch (color_type) {
        case SPNG_COLOR_TYPE_GRAYSCALE: return 1;
        case SPNG_COLOR_TYPE_GRAYSCALE_ALPHA: return 2;
        case SPNG_COLOR_TYPE_TRUECOLOR: return 3;
        case SPNG_COLOR_TYPE_TRUECOLOR_ALPHA: return 4;
        default: return 0;  // indexed: left to OpenImageIO
    }
}

// What comp::read reports: OpenImageIO's channel names for the layout.
void describe(int channels, int bit_depth, const std::string& colorspace, ReadReport& report) {
    static const char* const names[5][4] = {{}, {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
    report = ReadReport{};
    report.channels.assign(names[channels], names[channels] + channels);
    report.had_alpha = report.unassociated = channels == 2 || channels == 4;
    report.colorspace = colorspace;
    report.colour_channels = channels <= 2 ? 1 : 3;
    report.data_type = bit_depth == 16 ? "uint16" : "uint8";  // what the output type follows
}

}  // namespace

std::unique_ptr<BandSource> open_png_source(const std::string& path, const ReadOptions& options, ReadReport* report) {
    std::unique_ptr<std::FILE, FileClose> file(std::fopen(path.c_str(), "rb"));
    if (!file) throw IoError(path, "cannot open: " + std::string(std::strerror(errno)));
    SpngPtr ctx(spng_ctx_new(0));
    if (!ctx) throw IoError(path, "PNG: out of memory");
    spng_set_chunk_limits(ctx.get(), max_chunk_bytes, max_chunk_bytes);
    spng_set_png_file(ctx.get(), file.get());
    spng_ihdr ihdr{};
    if (int err = spng_get_ihdr(ctx.get(), &ihdr)) fail(path, "cannot read the header", err);
    const int channels = channels_of(ihdr.color_type);
    // What OpenImageIO reads differently (a colour key as alpha, an origin other than 0,0 (it
    // writes oFFs 0,0 into every PNG), sub-byte or
    // indexed samples) or in passes (interlacing) goes there.
    if (channels == 0 || (ihdr.bit_depth != 8 && ihdr.bit_depth != 16) || ihdr.interlace_method != 0) return nullptr;
    spng_trns trns{};
    spng_offs offs{};
    if (has_chunk(path, spng_get_trns(ctx.get(), &trns)) ||
        (has_chunk(path, spng_get_offs(ctx.get(), &offs)) && (offs.x != 0 || offs.y != 0)))
        return nullptr;
    // A row of samples and of floats, held to the budget before one is read (a small file
    // can claim 2^31 pixels a side); a whole image read is held to it by Image itself.
    const std::string what = "a row of a " + std::to_string(ihdr.width) + " x " + std::to_string(ihdr.height) + " PNG";
    if (ihdr.width > (1u << 30) || ihdr.height > (1u << 30))
        throw IoError(path, what + ": comp's images have at most 2^30 pixels a side");
    reserve_memory(checked_mul(std::size_t(ihdr.width), std::size_t(24), what), what);
    const std::string colorspace = colorspace_for(path, options.colorspace, false);
    if (report) describe(channels, ihdr.bit_depth, colorspace, *report);
    return std::make_unique<PngSource>(path, std::move(file), std::move(ctx), ihdr, channels, colorspace);
}

namespace {

int write_to_file(spng_ctx*, void* user, void* bytes, std::size_t length) {
    // A failed write is remembered by the AtomicFile, whose commit() then refuses the file.
    static_cast<AtomicFile*>(user)->write(bytes, length);
    return 0;
}

int filter_choice(const OutputPlan& plan) {
    static const struct {
        const char* name;
        int choice;
    } filters[] = {{"", SPNG_FILTER_CHOICE_UP},     {"up", SPNG_FILTER_CHOICE_UP},     {"none", SPNG_FILTER_CHOICE_NONE},
                   {"sub", SPNG_FILTER_CHOICE_SUB}, {"avg", SPNG_FILTER_CHOICE_AVG},   {"paeth", SPNG_FILTER_CHOICE_PAETH},
                   {"all", SPNG_FILTER_CHOICE_ALL}};
    for (const auto& f : filters)
        if (plan.png_filter == f.name) return f.choice;
    throw IoError(plan.path, "unknown PNG filter '" + plan.png_filter + "' (known: none, sub, up, avg, paeth, all)");
}

// "zip:N" or "N" (zlib's level); empty: 2, which on a 4K RGBA frame is ~4x faster than
// zlib's default 6 for files a few percent larger.
int compression_level(const OutputPlan& plan) {
    std::string level = plan.compression;
    if (level.empty()) return 2;
    if (level.rfind("zip:", 0) == 0) level.erase(0, 4);
    if (level.size() == 1 && level[0] >= '0' && level[0] <= '9') return level[0] - '0';
    throw IoError(plan.path, "PNG compression '" + plan.compression + "' is not zip:N with N a level from 0 to 9");
}

class PngWriter : public RowWriter {
  public:
    PngWriter(const OutputPlan& plan, const Box& frame, AtomicFile& file)
        : path_(plan.path), ctx_(spng_ctx_new(SPNG_CTX_ENCODER)) {
        if (!ctx_) throw IoError(path_, "PNG: out of memory");
        bytes_ = row_bytes(plan, frame.width(), plan.channels);
        spng_ihdr ihdr{};
        ihdr.width = std::uint32_t(frame.width());
        ihdr.height = std::uint32_t(frame.height());
        ihdr.bit_depth = plan.type == DataType::UInt16 ? 16 : 8;
        ihdr.color_type = plan.channels == 4 ? SPNG_COLOR_TYPE_TRUECOLOR_ALPHA : SPNG_COLOR_TYPE_TRUECOLOR;
        check(spng_set_png_stream(ctx_.get(), write_to_file, &file), "cannot start");
        check(spng_set_ihdr(ctx_.get(), &ihdr), "cannot write the header");
        check(spng_set_option(ctx_.get(), SPNG_IMG_COMPRESSION_LEVEL, compression_level(plan)), "compression level");
        check(spng_set_option(ctx_.get(), SPNG_FILTER_CHOICE, filter_choice(plan)), "filter");
        if (frame.x0 != 0 || frame.y0 != 0) {  // the frame's origin, as OpenImageIO writes it
            spng_offs offs{frame.x0, frame.y0, 0};
            check(spng_set_offs(ctx_.get(), &offs), "cannot write the origin");
        }
        if (color::exponent_curve(plan.colorspace)) check(spng_set_srgb(ctx_.get(), 0), "cannot mark sRGB");
        check(spng_encode_image(ctx_.get(), nullptr, 0, SPNG_FMT_PNG, SPNG_ENCODE_PROGRESSIVE | SPNG_ENCODE_FINALIZE),
              "cannot start encoding");
    }
    void write_row(const void* samples) override {
        const int err = spng_encode_row(ctx_.get(), samples, bytes_);
        if (err != 0 && err != SPNG_EOI) fail(path_, "cannot encode a row", err);
    }
    void finish() override {}  // the last row finalizes the file (SPNG_ENCODE_FINALIZE)

  private:
    void check(int err, const char* what) {
        if (err) fail(path_, what, err);
    }
    std::string path_;
    SpngPtr ctx_;
    std::size_t bytes_ = 0;
};

}  // namespace

std::unique_ptr<RowWriter> open_png_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file) {
    return std::make_unique<PngWriter>(plan, frame, file);
}

}  // namespace comp::detail

// comp — the fast OpenEXR path (internal to libcomp).
//
// Reading decodes chunks with OpenEXRCore straight into the Image's interleaved RGBA
// buffer, chunks split across threads; writing hands OpenEXR interleaved slices that point
// into the Image (ZIP and ZIPS through OpenEXRCore and libdeflate, exr_write_zip.h). No colour or alpha policy here: an EXR holds associated, linear values,
// which is what an Image is. io.cpp and exr_band.cpp decide when this path is used.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "comp/image.h"
#include "comp/io.h"

namespace comp::exr {

// How comp reads a channel name, case-insensitively: R/red, G/green, B/blue, A/alpha,
// Y/grey/gray/luminance, Z/depth. Shared by the fast path and the general path (libcomp/oiio/),
// so both pick the same channels from the same file.
enum class Role { R, G, B, A, Y, Z, None };
Role channel_role(const std::string& name);

// True when the file is a regular file that starts with the OpenEXR magic number. Never
// blocks (a FIFO is opened without waiting for a writer, and is not an EXR).
bool is_exr(const std::string& path);

// An open EXR file that the fast path can decode, band by band or whole.
class Reader {
  public:
    // Opens the part and layer `options` name (exr_layers.h) of a flat EXR whose colour is
    // R,G,B or Y in half or float (optional A, Z); nullptr when the file needs the general
    // OpenImageIO path. Parts OpenEXRCore cannot decode (DWA before 3.2) are decoded by
    // OpenEXR's C++ reader instead (exr_fallback.h), still band by band. Fills report's
    // channels, had_alpha, colour_channels, data_type and part when given; throws IoError
    // for a part or layer the file does not have.
    static std::unique_ptr<Reader> open(const std::string& path, const ReadOptions& options = {},
                                        ReadReport* report = nullptr);
    ~Reader();
    const Box& data() const;
    const Box& display() const;
    bool has_depth() const;
    // Decodes the rows of band.data(), which must be whole rows of data(), into band
    // (its depth too when band has depth). Rows may be read once each, in any order; a
    // chunk that straddles two bands is decoded once and kept until its rows are used.
    void read_rows(Image& band);
    // NaN/Inf among the R,G,B,A floats decoded so far.
    std::int64_t nonfinite() const;

  private:
    struct State;
    explicit Reader(std::unique_ptr<State> s);
    std::unique_ptr<State> s_;
};

// Reads the part and layer `options` name of a flat (not deep) EXR whose colour is R,G,B or Y in half or float, with
// optional A and Z; other channels are ignored. Tiled files give their level 0. Returns
// nullopt when the file needs the general OpenImageIO path (deep data, subsampled or uint
// channels, no R,G,B/Y). Throws IoError when the file is an EXR that fails to decode.
// Fills report.channels, had_alpha and nonfinite (NaN/Inf among the RGBA floats read).
std::optional<Image> read(const std::string& path, const ReadOptions& options, ReadReport& report);

enum class PixelType { Half, Float };

// An EXR file being written band by band into `file` (every write checked there; errors
// name its target): R,G,B,A in `type`, Z as float when `depth`. `compression` as for
// write(). The file is complete only after finish(); a Writer destroyed before that leaves
// a truncated temporary, which `file` removes unless committed.
// What an output holds besides R, G, B, A: Z (float), the header's picture attributes
// (comp/metadata.h) and an input's other channels, copied from its file as rows are
// written (exr_other_channels.h).
struct WriterExtras {
    bool depth = false;
    const Metadata* metadata = nullptr;
    const OtherChannels* other_channels = nullptr;  // null or empty: none
};

class Writer {
  public:
    Writer(detail::AtomicFile& file, const Box& display, const Box& data, PixelType type,
           const std::string& compression, const WriterExtras& extras = {});
    ~Writer();
    // Writes band.data(), which must be whole rows of data() continuing where the last
    // band ended. A band without depth writes +inf depth when the file has Z.
    void write_rows(const Image& band);
    // Closes the file; throws IoError if rows are missing or the close fails.
    void finish();

  private:
    struct State;
    std::unique_ptr<State> s_;
};

// Writes `image` (R,G,B,A in `type`, Z as float when it has depth, `extras`) with its data and
// display windows into `file`, which the caller commits. `compression` is an
// OpenImageIO/OpenEXR name: none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab,
// optionally with a level ("zip:6", "dwaa:45"); empty means zip. Throws IoError naming the
// file's target.
// `extras.depth` is the image's own (has_depth()).
void write(const Image& image, detail::AtomicFile& file, PixelType type, const std::string& compression,
           WriterExtras extras = {});

// Throws comp::Error listing the known names when `compression` is not one of them.
void check_compression(const std::string& compression);

// The most raw bytes one byte of a chunk stored with `compression` (an exr_compression_t)
// can decode to: what a header's declared sizes are held to against the file's size (flat
// pixels here, deep sample counts and samples in deep_exr.cpp).
std::uint64_t max_compression_ratio(int compression);

// Throws IoError when a header attribute of the EXR at `path` claims more bytes than the
// file has (OpenEXR would allocate what it claims): call before OpenEXR opens a file.
void check_header_sizes(const std::string& path);

}  // namespace comp::exr

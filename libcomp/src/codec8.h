// comp — PNG and JPEG without OpenImageIO (internal to libcomp).
//
// 8- and 16-bit PNG through libspng and JPEG through libjpeg-turbo's libjpeg API, behind
// comp's band source and sink (comp/stream.h) and under the policy of io_policy.h, so a
// PNG or JPEG job streams by rows and never loads the OpenImageIO module (about a second
// and 120 MB per process). Untrusted bytes go only through those libraries' decoders; what
// comp adds (rows into bands, the colour and alpha conversion) is in codec8.cpp,
// png_io.cpp and jpeg_io.cpp. Files these paths do not take (interlaced or low-bit-depth
// PNG, PNG with a tRNS colour key or an oFFs origin, CMYK JPEG) decline with nullptr and go
// through OpenImageIO as before, which reads them the same way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "atomic_file.h"
#include "comp/stream.h"
#include "io_policy.h"
#include "output_plan.h"

namespace comp::detail {

// Which of comp's own codecs reads a file, by its first bytes (not its name).
enum class Codec { None, Png, Jpeg };
Codec sniff_codec(const std::string& path);

// A band source for a PNG or JPEG file comp decodes itself; nullptr when the file is neither
// or is a variant left to OpenImageIO. Fills `report` (channels, alpha, colour space) when
// given. Throws IoError naming the file when it is one of them but cannot be decoded.
std::unique_ptr<BandSource> open_png_source(const std::string& path, const ReadOptions& options, ReadReport* report);
std::unique_ptr<BandSource> open_jpeg_source(const std::string& path, const ReadOptions& options,
                                             ReadReport* report);
std::unique_ptr<BandSource> open_codec_source(const std::string& path, const ReadOptions& options,
                                              ReadReport* report = nullptr);

// The whole image, through the same source (comp::read's path for PNG and JPEG).
std::optional<Image> read_codec(const std::string& path, const ReadOptions& options, ReadReport& report);

// True when comp writes this output itself (.png, .jpg, .jpeg), and the channels it stores.
bool codec_writes(const std::string& ext);
int codec_channels(const std::string& ext);

// Bytes of one row of `width` pixels with `channels` samples of plan's type (8 or 16 bits),
// as the PNG and JPEG writers take rows.
inline std::size_t row_bytes(const OutputPlan& plan, int width, int channels) {
    return std::size_t(width) * std::size_t(channels) * (plan.type == DataType::UInt16 ? 2 : 1);
}

// Writes the frame's rows, top to bottom, as samples of the plan's type and channels.
class RowWriter {
  public:
    virtual ~RowWriter() = default;
    virtual void write_row(const void* samples) = 0;
    virtual void finish() = 0;
};
// `frame` is the rectangle stored (its width and height are the file's).
std::unique_ptr<RowWriter> open_png_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file);
std::unique_ptr<RowWriter> open_jpeg_writer(const OutputPlan& plan, const Box& frame, AtomicFile& file);

// A band sink for .png and .jpg output (nullptr for other formats), and the whole-image
// write through the same rows (comp::write's path).
std::unique_ptr<BandSink> open_codec_sink(const std::string& path, const Box& display, const Box& data,
                                          const WriteOptions& options);
// The same sink over any RowWriter (a test's that keeps the rows in memory): the rows are
// encoded, refined near ties and handed to `writer` exactly as for a file.
std::unique_ptr<BandSink> open_row_sink(const OutputPlan& plan, const Box& frame, std::unique_ptr<RowWriter> writer);
// Fills report (channels stored, values clamped to [0, 1]) as the other writers do.
void write_codec(const Image& image, const OutputPlan& plan, AtomicFile& file, WriteReport& report);

}  // namespace comp::detail

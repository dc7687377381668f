// comp — deep images: per pixel a list of samples (premultiplied RGBA, Z, ZBack), and the
// operations of OpenEXR's "Interpreting OpenEXR Deep Pixels": tidy, merge, holdout,
// flatten, deepen. docs/deep.md explains the conventions; docs/numerical-policy.md the
// hard cases (alpha 1, alpha 0, zero thickness, coincident samples, NaN/Inf depth).
//
// Storage is one sample count per pixel plus one flat array of samples (each pixel's
// samples contiguous, offsets by prefix sum), never a vector per pixel: a deep merge of a
// 1920x1080 frame allocates a handful of arrays, not two million.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comp/image.h"
#include "comp/io.h"
#include "comp/stream.h"

namespace comp {

// One deep sample. Colour is premultiplied by alpha. z is the sample's front, zback its
// back (camera distance along the view axis, as OpenEXR's deep spec has it); z == zback is
// a point (hard-surface) sample, z < zback a volume of uniform density between them.
struct DeepSample {
    float r = 0, g = 0, b = 0, a = 0;
    float z = 0, zback = 0;
};

class DeepImage {
  public:
    DeepImage() = default;
    // A deep image whose pixel i (row-major over `data`) has counts[i] samples, all zero.
    // counts.size() must be data.area(). The sample array is held to the memory budget
    // (comp/limits.h); throws LimitError naming what asked for it.
    DeepImage(const Box& display, const Box& data, const std::vector<std::uint32_t>& counts);
    // The same in place, keeping the arrays' capacity (a band reader reuses one image for
    // every band rather than paging in fresh arrays each time).
    void reset(const Box& display, const Box& data, const std::vector<std::uint32_t>& counts);
    // The same from offsets (data.area() + 1 entries, offsets[0] == 0, non-decreasing) and
    // the samples they index: what the operations build.
    DeepImage(const Box& display, const Box& data, std::vector<std::uint64_t> offsets,
              std::vector<DeepSample> samples);

    const Box& display() const { return display_; }
    const Box& data() const { return data_; }
    std::size_t pixel_count() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
    std::uint64_t sample_count() const { return samples_.size(); }

    // The index of pixel (x, y), which must lie in the data window.
    std::size_t index(int x, int y) const {
        return std::size_t(y - data_.y0) * std::size_t(data_.width()) + std::size_t(x - data_.x0);
    }
    std::uint32_t count(std::size_t pixel) const { return std::uint32_t(offsets_[pixel + 1] - offsets_[pixel]); }
    std::uint64_t offset(std::size_t pixel) const { return offsets_[pixel]; }
    DeepSample* samples(std::size_t pixel) { return samples_.data() + offsets_[pixel]; }
    const DeepSample* samples(std::size_t pixel) const { return samples_.data() + offsets_[pixel]; }
    const std::vector<DeepSample>& all_samples() const { return samples_; }
    std::vector<DeepSample>& all_samples() { return samples_; }
    const std::vector<std::uint64_t>& offsets() const { return offsets_; }

  private:
    Box display_{}, data_{};
    std::vector<std::uint64_t> offsets_;  // pixel_count() + 1 entries
    std::vector<DeepSample> samples_;
};

// Sorted by (z, zback), volumes split where another sample starts or ends so that no two
// overlap, and coincident samples merged into one: the "tidy" form of OpenEXR's document.
// Depths are sanitized first (NaN becomes +inf; zback < z becomes zback = z). Every other
// operation accepts any deep image and tidies what it needs.
DeepImage tidy(const DeepImage& d);

// A and B's samples together, tidied: the deep `over` (which is symmetric: depth decides).
// Data window: the union. Display windows must agree; throws Error otherwise.
DeepImage deep_merge(const DeepImage& a, const DeepImage& b);

// A held out by B: A's samples (tidied and split where B's start or end), attenuated by
// what of B lies in front of each, and by B's share where they coincide. The samples are
// scaled so that flatten(result) is exactly A's part of flatten(deep_merge(A, B)):
// flatten(deep_holdout(A, B)) + flatten(deep_holdout(B, A)) = flatten(deep_merge(A, B)).
// (Scaling each sample by B's transmission alone would let A's far samples show through
// A's own opaque near ones once flattened.) Data window: A's.
DeepImage deep_holdout(const DeepImage& a, const DeepImage& b);

// The flat image: every pixel's tidied samples composited front to back (`over`), in
// double, rounded once. Its depth channel holds the nearest Z of a sample with alpha > 0
// (+inf where there is none).
Image flatten(const DeepImage& d);

// flatten(deep_merge(A, B)) without the merged deep image: the merged runs of each pixel
// composited as they are found (in double; the two differ only by the merge's rounding to
// float). `data`: the result's data window (empty: the union of A's and B's).
Image flatten_merge(const DeepImage& a, const DeepImage& b, const Box& data = {});

// The same two into `out`, over out's data window (any box; pixels outside the deep
// images' data windows are empty), its depth channel too when it has one: for a band
// buffer reused from band to band.
void flatten_into(const DeepImage& d, Image& out);
void flatten_merge_into(const DeepImage& a, const DeepImage& b, Image& out);

// One sample per pixel that holds anything (colour or alpha not zero): the pixel with
// Z = ZBack = its depth, or `z` where the image has no depth channel.
DeepImage deepen(const Image& x, float z = 1.f);

// --- files ---------------------------------------------------------------------------

// True when `path` is an OpenEXR file whose first part holds deep data. Throws IoError
// naming the attribute for an OpenEXR file whose header comp refuses to read at all (an
// attribute whose declared size is not its value's), which no reader, flat or deep, opens.
bool is_deep_exr(const std::string& path);

// Reads part 0 of a deep scanline or deep tiled EXR (level 0 of a tiled one): R,G,B,A (half or float; missing
// colour is 0, missing alpha 1), Z and ZBack (missing ZBack is Z). Sample counts are read
// first and the total held to the memory budget before any sample array is allocated.
// Throws IoError naming the file.
DeepImage read_deep(const std::string& path);
// The same, saying what was read: report.nonfinite (NaN/Inf among the samples' R, G, B, A,
// kept as they are), channels (the file's, in file order), data_type (the widest of R, G, B,
// A) and had_alpha (always: a flattened deep image has coverage).
DeepImage read_deep(const std::string& path, ReadReport& report);

// NaN/Inf values among the R, G, B, A of d's samples.
std::int64_t count_nonfinite(const DeepImage& d);

// A deep EXR read a band of rows at a time: opening reads every pixel's sample count (4
// bytes a pixel, under the budget); read_rows reads only the samples of the rows asked for,
// so a streaming consumer holds the counts plus a few bands. Rows may be read in any order.
// Throws IoError naming the file, as read_deep.
class DeepReader {
  public:
    explicit DeepReader(const std::string& path);
    ~DeepReader();
    DeepReader(const DeepReader&) = delete;
    DeepReader& operator=(const DeepReader&) = delete;
    const Box& data() const;
    const Box& display() const;
    // Rows [y0, y1) of data() (clipped to it): a DeepImage whose data window is those rows.
    DeepImage read_rows(int y0, int y1);
    // The same into `band`, reusing its arrays.
    void read_rows(int y0, int y1, DeepImage& band);
    // NaN/Inf values among the R, G, B, A of the samples read so far.
    std::int64_t nonfinite() const;
    // The file's channel names, in file order; the widest type of its R, G, B, A channels
    // ("half" or "float"; empty when it has none of them).
    std::vector<std::string> channels() const;
    const std::string& data_type() const;
    const std::string& path() const;
    // What read_deep(path, report) says of the file, with the NaN/Inf read so far.
    ReadReport report() const;

  private:
    struct State;
    std::unique_ptr<State> s_;
};

// A deep value computed a band of rows at a time: deep EXRs read band by band (DeepReader)
// and combined by deep_merge, deep_holdout and tidy, which work pixel by pixel and so need
// no rows but the band's. What a script's flatten() of deep files streams through
// (DeepFlattenSource) and merge_flatten_files use: peak memory is the files' sample counts
// plus a band of samples per file, whatever the frame size.
class DeepBands {
  public:
    static DeepBands file(const std::string& path);  // throws IoError, as DeepReader
    static DeepBands merge(DeepBands a, DeepBands b);    // a over b (deep_merge); one display window
    static DeepBands holdout(DeepBands a, DeepBands b);  // a out b (deep_holdout)
    static DeepBands tidy(DeepBands a);
    DeepBands(DeepBands&&) noexcept;
    DeepBands& operator=(DeepBands&&) noexcept;
    ~DeepBands();

    const Box& display() const;
    const Box& data() const;  // as the whole-image operation's result: merge the union, holdout A's
    // Rows [y0, y1) of the value (clipped to data()), into `band`.
    void read(int y0, int y1, DeepImage& band);
    // The flattened value over out's data window (rows of data(), or any box), depth too
    // when out has a depth channel: flatten(read(...)), or flatten_merge of a merge's two
    // operands, which skips building the merged samples.
    void flatten(Image& out);
    // The files read, in the order they appear (a file named twice is read twice).
    std::vector<const DeepReader*> files() const;
    // What it holds besides the caller's band: the files' counts and its band buffers.
    std::size_t resident_bytes() const;

  private:
    struct Node;
    explicit DeepBands(std::unique_ptr<Node> node);
    std::unique_ptr<Node> node_;
};

// flatten() of a DeepBands as an input of comp::stream: each band of rows flattened from
// the band's samples, with Z. Its report() is its files' together (NaN/Inf summed, the
// widest data type); bands().files() has each file's.
class DeepFlattenSource : public BandSource {
  public:
    explicit DeepFlattenSource(DeepBands bands);
    Box display() const override { return bands_.display(); }
    Box data() const override { return bands_.data(); }
    void read(Image& band) override { bands_.flatten(band); }
    bool has_depth() const override { return true; }
    std::size_t resident_bytes() const override;
    ReadReport report() const override;
    const DeepBands& bands() const { return bands_; }

  private:
    DeepBands bands_;
};

// Writes a deep scanline EXR (R,G,B,A in `data_type` "half" or "float" (empty: half),
// Z and ZBack in float) through a temporary renamed on success. `compression`: none, rle
// or zips (empty: zips), the ones OpenEXR 3.1 stores deep data with; anything else (zip
// too) throws Error.
void write_deep(const DeepImage& d, const std::string& path, const std::string& data_type = {},
                const std::string& compression = {});

// write_deep a band of rows at a time: each write() takes the next rows of `data` (whole
// rows, in increasing y), commit() publishes the file once every row is written. Destroyed
// without commit(), it leaves no file behind and any existing file untouched. Throws as
// write_deep, and Error for a band out of order.
class DeepWriter {
  public:
    DeepWriter(const std::string& path, const Box& display, const Box& data, const std::string& data_type = {},
               const std::string& compression = {});
    ~DeepWriter();
    DeepWriter(const DeepWriter&) = delete;
    DeepWriter& operator=(const DeepWriter&) = delete;
    void write(const DeepImage& band);
    void commit();

  private:
    struct State;
    std::unique_ptr<State> s_;
};

// Merges the deep EXRs `inputs` (one or more, one display window) and writes the flattened
// result to `output` (any format comp writes; colour and alpha, not Z), band by band: peak
// memory is every input's sample counts plus a few bands of samples. The same pixels as
// write(flatten(deep_merge(...))). Throws IoError naming the file at fault.
void merge_flatten_files(const std::vector<std::string>& inputs, const std::string& output,
                         const WriteOptions& options = {});

}  // namespace comp

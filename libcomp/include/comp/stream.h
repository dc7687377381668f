// comp — streaming evaluation: inputs read band by band, the fused DAG run on each band,
// the output written band by band, so peak memory is a few bands per input rather than
// whole images (and no whole-image buffer is ever first-touched). Sources and sinks apply
// the alpha and colour policy of comp::read and comp::write (comp/io.h, which this header
// builds on; io.h knows nothing of bands).
//
//     std::vector<std::unique_ptr<comp::BandSource>> sources = ...;   // open_band_source()
//     std::vector<comp::Image> bands(n);                              // one band image each
//     comp::Graph g;  ... g.input_band(bands[i], sources[i]->data(), name) ...
//     auto sink = comp::open_band_sink("out.exr", g.display(), g.extent(root), {});
//     comp::StreamStats s = comp::stream(g, root, {{sources[0].get(), &bands[0]}, ...}, *sink);
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comp/graph.h"
#include "comp/image.h"
#include "comp/io.h"

namespace comp {

// A bound on |stored - exact| of every value of an image whose exact colours c lie in
// [0, alpha] and alphas a in [0, 1], proportional to the values themselves where it can be
// (docs/numerical-policy.md, "Correctly rounded 8-bit output"):
//     |c' - c| <= colour_relative * c + colour_alpha * a + colour_absolute
//     |a' - a| <= alpha_relative * a + alpha_absolute
// An absolute bound E alone is {0, 0, E, 0, E}.
struct ErrorTerms {
    double colour_relative = 0, colour_alpha = 0, colour_absolute = 0;
    double alpha_relative = 0, alpha_absolute = 0;
};

// The exact values behind the floats a source stores, for 8-bit outputs that must be
// correctly rounded (docs/numerical-policy.md, "Correctly rounded 8-bit output"): an 8-bit
// file's floats round the exact decoding of its codes, and a result near a rounding tie is
// recomputed in double from these exact values.
class ExactValues {
  public:
    virtual ~ExactValues() = default;
    // A bound on |stored - exact| for every value, where every exact colour lies in
    // [0, alpha] and alpha in [0, 1].
    virtual double error() const = 0;
    // The same bound, relative to the values where it can be.
    virtual ErrorTerms error_terms() const {
        const double e = error();
        return {0, 0, e, 0, e};
    }
    // The exact values of `count` stored pixels (RGBA), from the stored floats alone.
    virtual void exact(const float* stored, double* rgba, std::size_t count) const = 0;
};

// The exact composite at a pixel of the result being streamed (ExactValues' use).
class ExactPixels {
  public:
    virtual ~ExactPixels() = default;
    // A bound on |stored result - exact result| for every value of the result.
    virtual double error() const = 0;
    // A bound on the same of the form ErrorTerms states (never looser than error() where
    // the result's exact values lie in range; error() alone where they may not).
    virtual ErrorTerms error_terms() const {
        const double e = error();
        return {0, 0, e, 0, e};
    }
    // Thread safe: a sink may ask for several pixels at once.
    virtual void value(int x, int y, double rgba[4]) = 0;
    // The pixels (xs[i], y), i < count, into rgba[4 i ..]: one pass of the program over them
    // all (a compact span), much cheaper per pixel than value(). Thread safe.
    virtual void values(int y, const int* xs, std::size_t count, double* rgba) {
        for (std::size_t i = 0; i < count; ++i) value(xs[i], y, rgba + 4 * i);
    }
};

// Supplies one input's pixels, a band of rows at a time, already premultiplied linear float.
class BandSource {
  public:
    virtual ~BandSource() = default;
    virtual Box display() const = 0;
    virtual Box data() const = 0;
    // Fills band over band.data(), which the caller sets to a slice of rows of data().
    // Bands are requested in increasing y.
    virtual void read(Image& band) = 0;
    // The source has a Z channel: read() fills band's depth too when band has one
    // (comp::stream gives the band of the input a result passes through a depth channel).
    virtual bool has_depth() const { return false; }
    // Bytes this source holds besides the band (decode buffers, or a whole decoded image).
    virtual std::size_t resident_bytes() const { return 0; }
    // What was found in the file (comp/io.h); nonfinite counts the values read so far.
    virtual ReadReport report() const { return {}; }
    // The exact values behind the stored floats, or nullptr when the floats are the values
    // (float files) or no exact model is known (a colour space OpenColorIO converts by row).
    virtual const ExactValues* exact_values() const { return nullptr; }
};

// Receives the output band by band (increasing y) and publishes it on commit(); destroyed
// without commit(), it leaves no file behind and any existing file untouched.
class BandSink {
  public:
    virtual ~BandSink() = default;
    virtual void write(const Image& band) = 0;
    // The same, where the exact composite of each pixel can be asked for (comp::stream gives
    // it when every input has ExactValues); an 8-bit sink recomputes near-tie pixels with it.
    virtual void write_exact(const Image& band, ExactPixels& exact) {
        (void)exact;
        write(band);
    }
    virtual void commit() = 0;
    virtual std::size_t resident_bytes() const { return 0; }
    // What the output lost (comp/io.h), complete after commit(); with WriteOptions::strict,
    // commit() throws IoError instead and publishes nothing.
    virtual WriteReport report() const { return {}; }
    // True when comp::stream may make every call of this sink (write and commit) on a thread
    // of its own, one at a time and in order, while the next band is read and composited:
    // the sink keeps nothing of a band after write() returns and touches nothing the band
    // loop uses (sources, the Graph). A sink that wraps another answers for both. False by
    // default: a sink written for the caller's thread (one holding a lock, an interpreter)
    // is fed from that thread.
    virtual bool writes_in_background() const { return false; }
};

// An image already in memory, served band by band (for tests, and formats read whole).
class ImageSource : public BandSource {
  public:
    explicit ImageSource(Image image, ReadReport report = {})
        : image_(std::move(image)), report_(std::move(report)) {}
    Box display() const override { return image_.display(); }
    Box data() const override { return image_.data(); }
    void read(Image& band) override;
    bool has_depth() const override { return image_.has_depth(); }
    std::size_t resident_bytes() const override { return image_.pixel_count() * (image_.has_depth() ? 20 : 16); }
    ReadReport report() const override { return report_; }

  private:
    Image image_;
    ReadReport report_;
};

// Band-by-band EXR, under the same policy as read() and write() (comp/io.h). The source
// decodes only the chunks a band needs (OpenEXRCore, threads across chunks); it is nullptr
// when the file is not one the fast EXR path decodes, or when options ask for a colour
// conversion (read the file whole with read() then). Z is served (as a distance, ReadOptions::depth)
// to a band with a depth channel. ReadOptions'
// layer and part apply as for read().
std::unique_ptr<BandSource> open_exr_band_source(const std::string& path, const ReadOptions& options = {});
// The sink writes each band as it comes to a temporary beside `path`, renamed over `path`
// on commit(); destroyed without commit() it removes the temporary. nullptr when `path` is
// not .exr, the data window is empty, or options ask for a colour conversion (collect the
// image and use write() then). Throws IoError, as write() would, for an output write()
// refuses (a bad data type or compression, a missing folder).
std::unique_ptr<BandSink> open_exr_band_sink(const std::string& path, const Box& display, const Box& data,
                                             const WriteOptions& options = {});

// Opens `path` for band reading: EXR files in comp's working space are decoded band by band
// (open_exr_band_source); every other file is read whole through comp::read (so the same
// alpha and colour policy applies) and served from memory.
std::unique_ptr<BandSource> open_band_source(const std::string& path, const ReadOptions& options = {});

// Opens `path` for band writing, to a temporary beside it renamed on commit: EXR output is
// written band by band (open_exr_band_sink); other formats collect the bands and call
// comp::write on commit.
std::unique_ptr<BandSink> open_band_sink(const std::string& path, const Box& display, const Box& data,
                                         const WriteOptions& options = {});

// The most pixels an output's data window may have: 2^32 by default (65536 x 65536, or
// 64 GiB as comp holds it; a bigger result is nearly always two layers placed far apart,
// whose union would take hours to walk and exabytes to store). The environment variable
// COMP_MAX_OUTPUT_PIXELS sets another limit. open_band_sink() refuses a larger data window
// with IoError naming the output, stream() with LimitError, before any band is read.
std::int64_t max_output_pixels();

struct StreamInput {
    BandSource* source;
    Image* band;  // the Image the Graph reads this input from (Graph::input_band)
};

struct StreamStats {
    int bands = 0;
    int band_rows = 0;
    std::size_t peak_bytes = 0;  // band buffers + output bands + what sources and sink hold
    // write_seconds is the sink's own time; with write_overlapped it ran beside the reading
    // and compositing of the next band (BandSink::writes_in_background), not after them.
    double read_seconds = 0, eval_seconds = 0, write_seconds = 0;
    bool write_overlapped = false;
};

// Evaluates root over its extent band by band: each input's band is read, the DAG runs
// over the band (evaluate_into), and the band goes to the sink; then the sink is committed.
// A sink that writes_in_background() is fed from a thread of its own, one band behind, when
// more than one thread may run (two output bands alternate); any other sink, or with
// EvalOptions::threads 1, on the calling thread.
// band_rows: 0 picks a height that keeps each input's band near 1 MiB (and a multiple of 32,
// OpenEXR's largest scanline chunk). Throws LimitError, before the first band, when the
// extent has more than max_output_pixels() or the band buffers exceed the memory budget.
StreamStats stream(const Graph& graph, NodeId root, const std::vector<StreamInput>& inputs, BandSink& sink,
                   const EvalOptions& options = {}, int band_rows = 0);

}  // namespace comp

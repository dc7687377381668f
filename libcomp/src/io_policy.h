// comp — the alpha and colour policy at the I/O edge (internal to libcomp).
//
// Inside comp a pixel is linear, premultiplied float. These are the one set of rules that
// convert to and from what files hold, shared by comp's EXR path (io.cpp, exr_band.cpp)
// and the OpenImageIO module (libcomp/oiio/), so both treat a file the same way.
// docs/numerical-policy.md states the policy for users; the functions here implement it,
// one rule each where the rules differ:
//
// Reading:  values -> float -> (unassociated file: linearize, then premultiply)
//                             (associated file: as stored; only a non-linear colour space
//                              override costs an unpremultiply/convert/premultiply)
// Writing:  the reverse: (unassociated format: unpremultiply, encode, quantize)
//                        (associated float format: as held)
//                        (no alpha in the format: the colour over black, encoded)
//
// premultiply() and unpremultiply() are public (comp/io.h) and defined in io_policy.cpp.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "comp/image.h"
#include "comp/stream.h"
#include "dither.h"

namespace comp::detail {

// Runs body(begin, end) over [0, count) in parallel spans; for per-pixel passes.
template <class Body>
void for_pixels(std::size_t count, Body body) {
    constexpr std::size_t grain = 32768;
    if (count <= grain) {
        body(std::size_t(0), count);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

// The type a file stores its values in.
enum class DataType { UInt8, UInt16, Half, Float };

inline bool is_float(DataType t) { return t == DataType::Half || t == DataType::Float; }

// Round-to-nearest of the exact value v * max (computed in double, where it is exact),
// after clamping to the format's range [0, 1]; NaN stores as 0. The one place integer
// output is quantized, so 8-bit files are correctly rounded.
template <class T>
T quantize(float v, double max) {
    if (!(v > 0.f)) return T(0);  // also NaN
    if (v >= 1.f) return T(max);
    return T(std::floor(double(v) * max + 0.5));
}

template <class T>
std::unique_ptr<T[]> quantize_all(const float* v, std::size_t n, double max) {
    std::unique_ptr<T[]> q(new T[n]);
    for_pixels(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) q[i] = quantize<T>(v[i], max);
    });
    return q;
}

// Values an integer format cannot hold: outside [0, 1], or NaN (WriteReport::clamped).
inline std::int64_t count_clamped(const float* v, std::size_t n) {
    std::int64_t bad = 0;
    // Branch-free, so the loop vectorizes (NaN fails every comparison but v != v).
    for (std::size_t i = 0; i < n; ++i) bad += int(v[i] < 0.f) | int(v[i] > 1.f) | int(v[i] != v[i]);
    return bad;
}

// Finite values that half rounds to +-inf: magnitudes of 65520 and more (65504 is half's
// largest; round to nearest even takes [65504, 65520) down to it). WriteReport::half_overflow.
inline std::int64_t count_half_overflow(const float* v, std::size_t n) {
    std::int64_t bad = 0;
    for (std::size_t i = 0; i < n; ++i) {  // branch-free, so the loop vectorizes; NaN is neither
        const float m = std::fabs(v[i]);
        bad += int(m >= 65520.f) & int(m < std::numeric_limits<float>::infinity());
    }
    return bad;
}

// NaN/Inf values among the R,G,B,A floats of img (ReadReport::nonfinite).
std::int64_t count_nonfinite(const Image& img);

// The file's colour space: the caller's choice, else the config's default for the file
// (color::default_space: file rules, then by the kind of values it stores). Throws IoError
// naming `path` for an unknown one or a config that gives none.
std::string colorspace_for(const std::string& path, const std::string& requested, bool float_values);

// comp's working space: the space the config's scene_linear role names (color::working_space).
std::string working_space();

// Converts premultiplied pixels whose colour is in `from` to `to` (unpremultiplying around
// a non-identity conversion).
void convert_associated(float* rgba, std::size_t count, const std::string& from, const std::string& to);

// The pixels to store, as float, in the format's channel layout (3: RGB, 4: RGBA), with
// the alpha and colour policy applied; `box` is the region written, zero outside the image's
// data window. `associated`: the format holds premultiplied colour (float files do).
std::unique_ptr<float[]> prepare(const Image& image, const Box& box, int channels, bool associated,
                                 const std::string& colorspace);

// Integer samples (8- or 16-bit, the layout a PNG or JPEG row holds: 1 grey, 2 grey + alpha,
// 3 RGB, 4 RGBA) to premultiplied linear RGBA floats, by the rule above: v * (1/max) in float
// (what OpenImageIO does), linearized, then premultiplied. Where the file's colour space is
// the working space or one curve from it (color::exponent_curve) the colour goes through a
// table of the very floats OpenColorIO gives for each code value (so the result is the same,
// bit for bit, as converting the image through OpenColorIO), else through OpenColorIO by row.
//
// exact_values(): for 8-bit samples decoded through such a table, the exact values behind
// the floats (each code's exact decoding times alpha code / 255, found again from the stored
// floats, which determine the codes), with the largest error of the stored floats found by
// trying every (colour code, alpha code) pair; nullptr otherwise.
class SampleDecoder {
  public:
    SampleDecoder(const std::string& colorspace, int bits);
    void decode(const void* samples, int channels, std::size_t count, float* rgba) const;
    const ExactValues* exact_values() const { return exact_.get(); }

  private:
    std::string colorspace_;
    int bits_;
    float scale_;
    std::shared_ptr<const std::vector<float>> colour_;  // code -> linear colour; null: OpenColorIO by row
    std::shared_ptr<const ExactValues> exact_;
};

// Premultiplied linear RGBA floats to the integer samples a file stores, by the writing rule
// above: channels 4 (unassociated RGBA): unpremultiply with alpha above 1 as 1, encode,
// quantize; channels 3: the colour over black, encoded, quantized. Every 8-bit value is the
// correctly rounded code of the exact encoding of the float it comes from: for the working
// space (quantize) and for a space one exponent curve away, by thresholds computed in long
// double (the smallest float whose exact encoding reaches each half code); other spaces and
// 16 bits go through OpenColorIO, then quantize. Not thread safe (one scratch row).
class SampleEncoder {
  public:
    SampleEncoder(const std::string& colorspace, DataType type, int channels);
    // With `dither` (WriteOptions::dither; 8-bit only), the row starts there in the frame and
    // is rounded by quantize_dithered (dither.h) from values OpenColorIO encodes.
    void encode(const float* rgba, std::size_t count, void* samples, const DitherOrigin* dither = nullptr);
    // Values encode() clamped so far (count_clamped on the straight, encoded-domain values:
    // the rule the OpenImageIO writer applies), for WriteReport::clamped.
    std::int64_t clamped() const { return clamped_; }

    // Correctly rounded bytes of exact values (docs/numerical-policy.md, "Correctly rounded
    // 8-bit output"): true for 8-bit output in the working space or one curve from it.
    bool rounds_exactly() const { return type_ == DataType::UInt8 && (identity_ || !thresholds_.empty()); }
    // After encode(rgba, count, samples): appends to `pixels` the index of every pixel whose
    // bytes could differ from those of its exact value when each of its stored values is
    // within `error` (ErrorTerms, comp/stream.h) of the exact one (a rounding threshold lies
    // within the error's reach). Pixels stored as (0, 0, 0, 0) are not listed. Needs
    // rounds_exactly().
    void near_ties(const float* rgba, std::size_t count, const std::uint8_t* samples, const ErrorTerms& error,
                   std::vector<int>& pixels) const;
    // The bytes of one pixel from its exact premultiplied value, by the same rule as encode()
    // (unpremultiply with alpha above 1 as 1, encode, round to nearest) done in double and
    // long double: the correctly rounded code of the exact encoding. Needs rounds_exactly().
    void encode_exact(const double* rgba, std::uint8_t* samples) const;

  private:
    std::uint8_t code(float v) const;
    std::uint8_t exact_code(double v) const;
    void build_reach_bounds();
    std::int64_t clamped_ = 0;
    std::string colorspace_;
    DataType type_;
    int channels_;
    bool identity_ = false;
    std::vector<float> scratch_;
    std::vector<float> thresholds_;     // 256: the smallest float that stores as k + 1; +inf last
    std::vector<std::uint8_t> bucket_;  // the code of the first float of each 2^15-float bucket
    std::vector<long double> exact_thresholds_;  // 255: where the exact encoding reaches k + 1/2
    // near_ties' bounds for each stored code (build_reach_bounds): colour, alpha's half codes.
    std::vector<double> below_, above_, half_below_, half_above_;
};

// The thresholds of an exponent curve (tests check them against the curve's exact values):
// thresholds[k] is the smallest float x whose exact encoding e(x) has 255 * e(x) >= k + 0.5,
// for k = 0 .. 254.
std::vector<float> exponent_thresholds(double gamma, double offset);

}  // namespace comp::detail

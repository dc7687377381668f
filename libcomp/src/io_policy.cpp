// comp — the alpha and colour policy at the I/O edge (io_policy.h says what it owns).
#include "io_policy.h"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <tuple>

#include "color.h"
#include "comp/error.h"
#include "comp/io.h"

namespace comp {
namespace detail {

std::int64_t count_nonfinite(const Image& img) {
    std::int64_t n = 0;
    img.for_each_row([&](const float* p, std::size_t pixels) {
        for (std::size_t i = 0; i < pixels * 4; ++i) n += !std::isfinite(p[i]);
    });
    return n;
}

std::string colorspace_for(const std::string& path, const std::string& requested, bool float_values) {
    try {
        return requested.empty() ? color::default_space(path, float_values) : color::canonical(requested);
    } catch (const Error& e) {
        // A name the caller gave that the config lacks is the option's fault, not the file's.
        if (!requested.empty()) throw OptionError(path, e.what());
        throw IoError(path, e.what());
    }
}

std::string working_space() { return color::working_space(); }

// Colour conversions are defined on unassociated colour, so a non-identity conversion of
// associated pixels divides by alpha first and multiplies back after (alpha-0 colour is
// lost there).
void convert_associated(float* rgba, std::size_t count, const std::string& from, const std::string& to) {
    if (color::is_identity(from, to)) return;
    unpremultiply(rgba, count, false);
    color::convert(rgba, count, from, to);
    premultiply(rgba, count);
}

std::unique_ptr<float[]> prepare(const Image& image, const Box& box, int channels, bool associated,
                                 const std::string& colorspace) {
    // Buffers here are not zero-filled first: every value is written once.
    const std::size_t count = std::size_t(box.area());
    std::unique_ptr<float[]> rgba(new float[count * 4]);
    for (int y = box.y0; y < box.y1; ++y) {
        float* out = rgba.get() + std::size_t(y - box.y0) * box.width() * 4;
        Box inside = intersect(Box{box.x0, y, box.x1, y + 1}, image.data());
        if (inside.empty()) {
            std::fill(out, out + std::size_t(box.width()) * 4, 0.f);
            continue;
        }
        std::fill(out, out + std::size_t(inside.x0 - box.x0) * 4, 0.f);
        std::memcpy(out + std::size_t(inside.x0 - box.x0) * 4, image.pixel(inside.x0, y),
                    std::size_t(inside.width()) * 4 * sizeof(float));
        std::fill(out + std::size_t(inside.x1 - box.x0) * 4, out + std::size_t(box.width()) * 4, 0.f);
    }
    if (channels == 3) {
        // No alpha in the format: the premultiplied colour is the image over black.
        color::convert(rgba.get(), count, working_space(), colorspace);
        for (std::size_t i = 0; i < count; ++i)  // pack RGBA to RGB in place, front to back
            for (int c = 0; c < 3; ++c) rgba[i * 3 + c] = rgba[i * 4 + c];
        return rgba;
    }
    if (associated) {
        convert_associated(rgba.get(), count, working_space(), colorspace);
    } else {
        // Unassociated format (alpha stops at 1): unpremultiply, then encode.
        unpremultiply(rgba.get(), count, true);
        color::convert(rgba.get(), count, working_space(), colorspace);
    }
    return rgba;
}

namespace {

template <class T>
void decode_samples(const T* in, int channels, std::size_t count, float scale, const float* colour, float* rgba) {
    // Grey feeds R, G and B; without alpha the pixel is opaque.
    const bool grey = channels <= 2, alpha = channels == 2 || channels == 4;
    for (std::size_t i = 0; i < count; ++i, in += channels, rgba += 4) {
        for (int c = 0; c < 3; ++c) {
            const T v = in[grey ? 0 : c];
            rgba[c] = colour ? colour[v] : float(v) * scale;
        }
        rgba[3] = alpha ? float(in[channels - 1]) * scale : 1.f;
    }
}

// Scales one exponent curve's exact encoding and decoding, in long double.
struct ExactCurve {
    long double g, o, y_break, slope;
    ExactCurve(double gamma, double offset) : g(gamma), o(offset) {
        y_break = o / (g - 1);
        slope = y_break / std::pow((y_break + o) / (1 + o), g);  // the tangent through 0
    }
    long double decode(long double y) const { return y < y_break ? y / slope : std::pow((y + o) / (1 + o), g); }
};

// The exact values behind 8-bit samples decoded through a table (SampleDecoder): a stored
// alpha is float(a8) * (1/255f), so a8 is its nearest code; a stored colour is
// float(table[k] * alpha), increasing in k, so k is found again by bisection. The exact
// value is decode(k / 255) * a8 / 255 (in long double, then double).
class ExactDecoding : public ExactValues {
  public:
    ExactDecoding(std::shared_ptr<const std::vector<float>> table, std::vector<double> exact, float scale)
        : table_(std::move(table)), exact_(std::move(exact)), scale_(scale) {
        // The largest error of any stored value, over every (colour code, alpha code) pair:
        // absolute, and relative to the exact value (where that is 0, absolute).
        long double worst = 0, colour_rel = 0, alpha_rel = 0, at_zero = 0;
        auto count = [&](long double stored, long double exact, long double& rel) {
            const long double e = std::fabs(stored - exact);
            worst = std::max(worst, e);
            if (exact > 0) rel = std::max(rel, e / exact);
            else at_zero = std::max(at_zero, e);
        };
        for (int a8 = 0; a8 < 257; ++a8) {  // 256: a file without alpha (1, exactly)
            const float af = a8 == 256 ? 1.f : float(a8) * scale_;
            const long double A = a8 == 256 ? 1.L : a8 / 255.L;
            count(af, A, alpha_rel);
            for (std::size_t k = 0; k < 256; ++k)
                count((long double)((*table_)[k] * af), (long double)exact_[k] * A, colour_rel);
        }
        const double m = 1 + 1e-9;  // the last digits of exact_[k] * A, rounded to double
        error_ = double(worst) * m;
        terms_ = {double(colour_rel) * m, 0, double(at_zero) * m, double(alpha_rel) * m, double(at_zero) * m};
    }
    double error() const override { return error_; }
    ErrorTerms error_terms() const override { return terms_; }
    void exact(const float* stored, double* rgba, std::size_t count) const override {
        const std::vector<float>& t = *table_;
        for (std::size_t i = 0; i < count; ++i, stored += 4, rgba += 4) {
            const long a8 = std::clamp(std::lround(double(stored[3]) * 255.0), 0L, 255L);
            const float af = stored[3];  // a file without alpha stores 1
            if (af != float(a8) * scale_ && af != 1.f) {  // not what this table decodes: the float is all there is
                for (int c = 0; c < 4; ++c) rgba[c] = stored[c];
                continue;
            }
            rgba[3] = a8 / 255.0;
            for (int c = 0; c < 3; ++c) {
                std::size_t lo = 0, hi = 255;  // the first k whose stored colour reaches stored[c]
                while (lo < hi) {
                    const std::size_t mid = (lo + hi) / 2;
                    if (t[mid] * af < stored[c]) lo = mid + 1;
                    else hi = mid;
                }
                rgba[c] = t[lo] * af == stored[c] ? double((long double)exact_[lo] * a8 / 255.L) : stored[c];
            }
        }
    }

  private:
    std::shared_ptr<const std::vector<float>> table_;
    std::vector<double> exact_;  // code -> exact linear colour
    float scale_;
    double error_ = 0;
    ErrorTerms terms_;
};

}  // namespace

namespace {

// The decode tables made so far, by ($OCIO, colour space, bits): eight inputs of one kind
// build one table, and a 16-bit one (65536 values through OpenColorIO) only once.
std::shared_ptr<const std::vector<float>> decode_table(const std::string& colorspace, int bits, float scale) {
    static std::mutex mutex;
    static std::map<std::tuple<std::string, std::string, int>, std::shared_ptr<const std::vector<float>>> tables;
    const char* ocio = std::getenv("OCIO");
    const auto key = std::make_tuple(std::string(ocio ? ocio : ""), colorspace, bits);
    {
        std::lock_guard lock(mutex);
        if (auto it = tables.find(key); it != tables.end()) return it->second;
    }
    // A channel-by-channel conversion: the table holds exactly what OpenColorIO gives.
    auto table = std::make_shared<std::vector<float>>(std::size_t(1) << bits);
    std::vector<float> rgba(table->size() * 4, 0.f);
    for (std::size_t v = 0; v < table->size(); ++v) rgba[v * 4] = float(v) * scale;
    color::convert(rgba.data(), table->size(), colorspace, working_space());
    for (std::size_t v = 0; v < table->size(); ++v) (*table)[v] = rgba[v * 4];
    std::lock_guard lock(mutex);
    return tables.emplace(key, std::move(table)).first->second;
}

}  // namespace

SampleDecoder::SampleDecoder(const std::string& colorspace, int bits)
    : colorspace_(colorspace), bits_(bits), scale_(1.0f / float((1 << bits) - 1)) {
    const bool identity = color::is_identity(colorspace, working_space());
    const std::optional<color::ExponentCurve> curve = color::exponent_curve(colorspace);
    if (!identity && !curve) return;
    colour_ = decode_table(colorspace, bits, scale_);
    if (bits != 8) return;
    std::vector<double> exact(256);
    for (int k = 0; k < 256; ++k)
        exact[std::size_t(k)] = identity ? k / 255.0 : double(ExactCurve(curve->gamma, curve->offset).decode(k / 255.L));
    exact_ = std::make_shared<ExactDecoding>(colour_, std::move(exact), scale_);
}

void SampleDecoder::decode(const void* samples, int channels, std::size_t count, float* rgba) const {
    const float* table = colour_ ? colour_->data() : nullptr;
    if (bits_ == 8) decode_samples(static_cast<const std::uint8_t*>(samples), channels, count, scale_, table, rgba);
    else decode_samples(static_cast<const std::uint16_t*>(samples), channels, count, scale_, table, rgba);
    if (!table) color::convert(rgba, count, colorspace_, working_space());
    // The same premultiply as the whole-image path, so the bits match.
    for (std::size_t i = 0; i < count; ++i) {
        float* p = rgba + i * 4;
        p[0] *= p[3];
        p[1] *= p[3];
        p[2] *= p[3];
    }
}

std::vector<float> exponent_thresholds(double gamma, double offset) {
    const ExactCurve curve(gamma, offset);
    std::vector<float> t(255);
    for (int k = 0; k < 255; ++k) {
        const long double x = curve.decode((k + 0.5L) / 255.L);  // where 255 e(x) = k + 1/2
        float f = float(x);
        if ((long double)f < x) f = std::nextafter(f, 2.f);
        while (f > 0 && (long double)std::nextafter(f, 0.f) >= x) f = std::nextafter(f, 0.f);
        t[std::size_t(k)] = f;
    }
    return t;
}

SampleEncoder::SampleEncoder(const std::string& colorspace, DataType type, int channels)
    : colorspace_(colorspace), type_(type), channels_(channels) {
    identity_ = color::is_identity(working_space(), colorspace);
    const std::optional<color::ExponentCurve> curve = color::exponent_curve(colorspace);
    if (identity_ || type != DataType::UInt8 || !curve) {
        build_reach_bounds();
        return;
    }
    thresholds_ = exponent_thresholds(curve->gamma, curve->offset);
    const ExactCurve exact(curve->gamma, curve->offset);
    for (int k = 0; k < 255; ++k) exact_thresholds_.push_back(exact.decode((k + 0.5L) / 255.L));
    thresholds_.push_back(std::numeric_limits<float>::infinity());
    // Buckets of 2^15 consecutive floats in [0, 1): at most one threshold falls in each
    // (thresholds are >= 0.4 % apart, a bucket spans 0.4 % at most), so code() steps once.
    bucket_.resize((std::bit_cast<std::uint32_t>(1.f) >> 15) + 1);
    std::uint8_t k = 0;
    for (std::size_t b = 0; b < bucket_.size(); ++b) {
        const float first = std::bit_cast<float>(std::uint32_t(b << 15));
        while (first >= thresholds_[k]) ++k;
        bucket_[b] = k;
    }
    build_reach_bounds();
}

std::uint8_t SampleEncoder::code(float v) const {
    if (!(v > 0.f)) return 0;  // also NaN
    if (v >= 1.f) return 255;
    std::uint8_t k = bucket_[std::bit_cast<std::uint32_t>(v) >> 15];
    while (v >= thresholds_[k]) ++k;
    return k;
}

void SampleEncoder::encode(const float* rgba, std::size_t count, void* samples, const DitherOrigin* dither) {
    if (type_ != DataType::UInt8) dither = nullptr;
    scratch_.assign(rgba, rgba + count * 4);
    float* p = scratch_.data();
    if (channels_ == 4) unpremultiply(p, count, true);
    const std::size_t n = count * std::size_t(channels_);
    if (!identity_ && (thresholds_.empty() || dither)) color::convert(p, count, working_space(), colorspace_);
    if (channels_ == 3)  // pack RGBA to RGB in place, front to back
        for (std::size_t i = 0; i < count; ++i)
            for (int c = 0; c < 3; ++c) p[i * 3 + c] = p[i * 4 + c];
    clamped_ += count_clamped(p, n);
    if (type_ == DataType::UInt16) {
        auto* out = static_cast<std::uint16_t*>(samples);
        for (std::size_t i = 0; i < n; ++i) out[i] = quantize<std::uint16_t>(p[i], 65535.0);
        return;
    }
    auto* out = static_cast<std::uint8_t*>(samples);
    if (dither) {
        quantize_dithered(p, count, channels_, *dither, out);
        return;
    }
    if (thresholds_.empty()) {
        for (std::size_t i = 0; i < n; ++i) out[i] = quantize<std::uint8_t>(p[i], 255.0);
        return;
    }
    for (std::size_t i = 0; i < n; ++i)  // alpha (every fourth value of RGBA) is never encoded
        out[i] = channels_ == 4 && i % 4 == 3 ? quantize<std::uint8_t>(p[i], 255.0) : code(p[i]);
}

// The reach test's bounds for each stored code k: v may store another code when the exact
// value can reach below[k] or at or above above[k]. thresholds_[k] is the smallest float at or
// above the exact threshold, so a float's slack goes with it; in the working space the half
// codes (k +- 1/2) / 255, with a double's slack for the division. Outside [0, 255]: infinite.
void SampleEncoder::build_reach_bounds() {
    const double inf = std::numeric_limits<double>::infinity();
    below_.assign(256, -inf);
    above_.assign(256, inf);
    half_below_.assign(256, -inf);
    half_above_.assign(256, inf);
    for (int k = 0; k < 256; ++k) {
        if (k < 255) half_above_[std::size_t(k)] = (k + 0.5) / 255.0 * (1 - 0x1p-50);
        if (k > 0) half_below_[std::size_t(k)] = (k - 0.5) / 255.0 * (1 + 0x1p-50);
        if (identity_) {
            above_[std::size_t(k)] = half_above_[std::size_t(k)];
            below_[std::size_t(k)] = half_below_[std::size_t(k)];
        } else if (!thresholds_.empty()) {
            if (k < 255) above_[std::size_t(k)] = double(thresholds_[std::size_t(k)]) * (1 - 0x1p-23);
            if (k > 0) below_[std::size_t(k)] = double(thresholds_[std::size_t(k) - 1]);
        }
    }
}

void SampleEncoder::near_ties(const float* rgba, std::size_t count, const std::uint8_t* samples,
                              const ErrorTerms& error, std::vector<int>& pixels) const {
    const float* p = scratch_.data();  // what encode() rounded: straight colour (4) or packed RGB (3)
    const int n = channels_;
    // |a' - a| <= rho a + ta with a <= |a'| + |a' - a|, so |a' - a| <= (rho |a'| + ta) / (1 - rho);
    // likewise the colour's, with the exact alpha at most |a'| + that.
    const double rho = error.alpha_relative, ta = error.alpha_absolute, over_r = 1 / (1 - error.colour_relative);
    const double over_rho = 1 / (1 - rho), r = error.colour_relative * over_r;
    const double* below = below_.data();
    const double* above = above_.data();
    for (std::size_t i = 0; i < count; ++i) {
        const float* q = rgba + i * 4;
        if (q[0] == 0.f && q[1] == 0.f && q[2] == 0.f && q[3] == 0.f) continue;
        const std::uint8_t* s = samples + i * std::size_t(n);
        const float* v = p + i * std::size_t(n);
        const double alpha = double(q[3]), ea = (rho * std::fabs(alpha) + ta) * over_rho;
        const double base = (error.colour_alpha * (std::fabs(alpha) + ea) + error.colour_absolute) * over_r;
        // |C - c'/a'| <= (e_c + |c'/a'| e_a) / (a' - e_a), a' = min(alpha', 1), plus the
        // division's rounding (|v| 2^-23).
        double over_a = 1, per_v = 0x1p-23;
        if (n == 4) {
            const double low = std::min(alpha, 1.0) - ea;
            if (!(low > 0) || alpha + ea >= half_above_[s[3]] || alpha - ea < half_below_[s[3]]) {
                pixels.push_back(int(i));
                continue;
            }
            over_a = 1 / low;
            per_v += (1 + 0x1p-23) * ea * over_a;
        }
        bool near = false;
        for (int c = 0; c < 3; ++c) {
            const double x = double(v[c]);
            const double reach = (r * std::fabs(double(q[c])) + base) * over_a + std::fabs(x) * per_v;
            near |= x + reach >= above[s[c]] || x - reach < below[s[c]];
        }
        if (near) pixels.push_back(int(i));
    }
}

std::uint8_t SampleEncoder::exact_code(double v) const {
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    if (identity_) return std::uint8_t(std::floor(v * 255.0 + 0.5));
    // The number of exact thresholds at or below v.
    return std::uint8_t(std::upper_bound(exact_thresholds_.begin(), exact_thresholds_.end(), (long double)v) -
                        exact_thresholds_.begin());
}

void SampleEncoder::encode_exact(const double* rgba, std::uint8_t* samples) const {
    if (channels_ == 3) {  // the colour over black
        for (int c = 0; c < 3; ++c) samples[c] = exact_code(rgba[c]);
        return;
    }
    const double a = std::min(rgba[3], 1.0);
    for (int c = 0; c < 3; ++c) samples[c] = a > 0 ? exact_code(rgba[c] / a) : 0;
    samples[3] = !(rgba[3] > 0) ? 0 : rgba[3] >= 1 ? 255 : std::uint8_t(std::floor(rgba[3] * 255.0 + 0.5));
}

}  // namespace detail

// ---------------------------------------------------------------- public (comp/io.h)

void unpremultiply(float* rgba, std::size_t count, bool alpha_above_one_as_one) {
    detail::for_pixels(count, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            float* p = rgba + i * 4;
            float a = p[3];
            if (alpha_above_one_as_one && a > 1.f) a = 1.f;
            if (!(a > 0.f)) {
                // Nothing to divide by: a transparent pixel's colour is stored as 0 (an
                // emissive alpha-0 pixel, c > 0 at a = 0, has no unassociated form).
                p[0] = p[1] = p[2] = 0.f;
                continue;
            }
            for (int c = 0; c < 3; ++c) p[c] = std::clamp(p[c] / a, -FLT_MAX, FLT_MAX);
        }
    });
}

void premultiply(float* rgba, std::size_t count) {
    detail::for_pixels(count, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            float* p = rgba + i * 4;
            p[0] *= p[3];
            p[1] *= p[3];
            p[2] *= p[3];
        }
    });
}

}  // namespace comp

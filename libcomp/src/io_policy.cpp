// comp — the alpha and colour policy at the I/O edge (io_policy.h says what it owns).
#include "io_policy.h"

#include <algorithm>
#include <cfloat>
#include <cstring>

#include "color.h"
#include "comp/error.h"
#include "comp/io.h"

namespace comp {
namespace detail {

std::int64_t count_nonfinite(const Image& img) {
    const float* p = img.pixels();
    std::int64_t n = 0;
    for (std::size_t i = 0, e = img.pixel_count() * 4; i < e; ++i) n += !std::isfinite(p[i]);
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

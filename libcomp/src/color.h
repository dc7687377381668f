// comp — colour conversion through OpenColorIO (internal to libcomp).
//
// The one place that knows about OCIO: which config is active, which colour spaces it
// offers, and how to convert the RGB of interleaved RGBA float pixels between them.
// Alpha is never touched here; the alpha policy lives in io_policy.h.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace comp::color {

// The colour spaces of the active config: the file named by $OCIO when that is set and
// non-empty, else comp's built-in config (libcomp/ocio/config.ocio). The config is loaded
// once per distinct $OCIO value, so changing $OCIO at run time takes effect.
std::vector<std::string> names();

// The config's own name for `name` (which may be an alias, e.g. "srgb" -> "sRGB").
// Throws comp::Error listing the known colour spaces when there is no such space.
std::string canonical(const std::string& name);

// comp's working space: the space the config's scene_linear role names. Throws comp::Error
// naming the config and listing its spaces when it has no such role.
std::string working_space();

// The space a file at `path` holds by default: the config's file rules (OCIO v2) where a
// rule other than Default matches the path; otherwise the working space for float files and,
// for integer files, the first of the roles matte_paint, color_picking, texture_paint, else
// a space named "sRGB". Throws comp::Error listing the config's spaces when none applies.
std::string default_space(const std::string& path, bool float_values);

// True when converting from `from` to `to` leaves every value unchanged (same space, or
// an OCIO no-op such as data spaces), so callers can skip the pass.
bool is_identity(const std::string& from, const std::string& to);

// Converts the RGB of `count` interleaved RGBA float pixels in place from colour space
// `from` to `to`; the fourth float of each pixel is left exactly as it was. Uses a cached
// float CPU processor optimized only losslessly (no fast pow/log approximations), and
// splits large spans across threads.
void convert(float* rgba, std::size_t count, const std::string& from, const std::string& to);

// A power curve with a linear toe, OpenColorIO's ExponentWithLinearTransform (sRGB is gamma
// 2.4, offset 0.055): decode(y) = ((y + offset) / (1 + offset))^gamma above the break
// offset / (gamma - 1), the tangent line through 0 below it.
struct ExponentCurve {
    double gamma = 1, offset = 0;
};

// The curve when `space` is the working space encoded by one ExponentWithLinearTransform,
// the same for R, G and B (the built-in sRGB is): the I/O edge then converts 8-bit values
// by exact tables instead of through OpenColorIO's float processor. nullopt otherwise.
std::optional<ExponentCurve> exponent_curve(const std::string& space);

}  // namespace comp::color

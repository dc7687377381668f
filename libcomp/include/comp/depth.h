// comp — Z compositing of flat images with depth (docs/deep.md): what an image's depth
// channel means, the conventions files store it in, and `zover`, the per-pixel nearer over
// the farther (Nuke's ZMerge, oiiotool's --zover).
//
// comp's Z is the camera distance along the view axis (-z in eye space, as OpenEXR's deep
// spec has it): positive in front of the camera, larger is farther, +inf where nothing is.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "comp/image.h"

namespace comp {

// How a file stores depth. Distance: comp's own (empty is +inf). ZeroIsInfinity: as
// Distance, but 0 means "nothing here" (renderers that clear Z to 0; oiiotool's
// --zover:zeroisinf=1). Reciprocal: the file holds 1/Z (0 is infinitely far).
enum class DepthConvention { Distance, ZeroIsInfinity, Reciprocal };

// "distance" (or ""), "zeroisinf", "1/z"; nullopt for anything else.
std::optional<DepthConvention> parse_depth_convention(std::string_view name);
// The names parse_depth_convention knows, for messages: "distance, zeroisinf, 1/z".
std::string depth_convention_names();

// Converts img's depth channel (if any) from `from` to comp's Distance, in place.
void depth_to_distance(Image& img, DepthConvention from);

// Per pixel, the nearer of A and B over the farther, by their depth channels; the result's
// depth is the nearer Z. Ties go to A (A over B). NaN depth counts as +inf. Outside an
// operand's data window it is (0,0,0,0) at +inf. Data window: the union. Both operands
// need a depth channel and the same display window; throws Error otherwise. At
// anti-aliased edges a pixel holds two surfaces but one Z, so zover picks one of them for
// the whole pixel: the limit docs/deep.md shows, and why deep images exist.
Image zover(const Image& a, const Image& b);

}  // namespace comp

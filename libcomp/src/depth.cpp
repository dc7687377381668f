// comp — Z compositing (comp/depth.h): depth conventions at the file edge, and zover.
#include "comp/depth.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "comp/error.h"

namespace comp {

namespace {
constexpr float inf = std::numeric_limits<float>::infinity();

float near_or_inf(float z) { return std::isnan(z) ? inf : z; }
float clamp01(float a) { return a > 1.f ? 1.f : a > 0.f ? a : 0.f; }
}  // namespace

std::optional<DepthConvention> parse_depth_convention(std::string_view name) {
    if (name.empty() || name == "distance") return DepthConvention::Distance;
    if (name == "zeroisinf") return DepthConvention::ZeroIsInfinity;
    if (name == "1/z") return DepthConvention::Reciprocal;
    return std::nullopt;
}

std::string depth_convention_names() { return "distance, zeroisinf, 1/z"; }

void depth_to_distance(Image& img, DepthConvention from) {
    if (!img.has_depth() || from == DepthConvention::Distance || img.empty()) return;
    const int w = img.data().width();
    for (int y = img.data().y0; y < img.data().y1; ++y) {
        float* z = img.depth_row(y);
        for (int x = 0; x < w; ++x) {
            if (from == DepthConvention::ZeroIsInfinity) z[x] = z[x] == 0.f ? inf : z[x];
            else z[x] = z[x] == 0.f ? inf : 1.f / z[x];  // 1/0 is +inf either sign of zero
        }
    }
}

Image zover(const Image& a, const Image& b) {
    if (!a.has_depth() || !b.has_depth())
        throw Error(std::string("zover: ") + (a.has_depth() ? "B" : "A") +
                    " has no depth channel (Z); render it with pass=\"depth\" or read a file with a Z channel");
    if (!(a.display() == b.display()))
        throw Error("zover: display windows differ (" + to_string(a.display()) + " and " + to_string(b.display()) + ")");
    const Box data = hull(a.data(), b.data());
    Image out(a.display(), data, Init::Uninitialized, true);
    tbb::parallel_for(tbb::blocked_range<int>(data.y0, data.y1, 16), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y != rows.end(); ++y) {
            float* o = out.row(y);
            float* oz = out.depth_row(y);
            for (int x = data.x0; x < data.x1; ++x, o += 4, ++oz) {
                const Pixel pa = a.at(x, y), pb = b.at(x, y);
                const float za = near_or_inf(a.depth_at(x, y)), zb = near_or_inf(b.depth_at(x, y));
                const bool a_front = za <= zb;
                const Pixel& f = a_front ? pa : pb;
                const Pixel& k = a_front ? pb : pa;
                // The same arithmetic as the `over` kernel: F + (1 - clamp(aF)) * K.
                const float t = 1.f - clamp01(f[3]);
                for (int c = 0; c < 4; ++c) o[c] = f[c] + t * k[c];
                *oz = a_front ? za : zb;
            }
        }
    });
    return out;
}

}  // namespace comp

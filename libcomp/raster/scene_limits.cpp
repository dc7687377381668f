// comp::raster — the one scene limit read from the environment (raster/scene_limits.h).
#include "raster/scene_limits.h"

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <string>

#include "comp/error.h"

namespace comp::raster::limits {

namespace {
std::size_t triangles_from_environment() {
    const char* env = std::getenv("COMP_MAX_TRIANGLES");
    if (!env || !*env) return default_max_scene_triangles;
    std::size_t n = 0;
    const char* end = env + std::strlen(env);
    auto [p, ec] = std::from_chars(env, end, n);
    if (ec != std::errc() || p != end || n == 0)
        throw Error("COMP_MAX_TRIANGLES: '" + std::string(env) + "' is not a positive whole number");
    return n;
}
}  // namespace

std::size_t max_scene_triangles() {
    static const std::size_t n = triangles_from_environment();
    return n;
}

}  // namespace comp::raster::limits

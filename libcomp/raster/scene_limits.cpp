// comp::raster — the one scene limit read from the environment (raster/scene_limits.h).
#include "raster/scene_limits.h"

#include "comp/limits.h"

namespace comp::raster::limits {

std::size_t max_scene_triangles() {
    static const std::size_t n = limit_from_environment("COMP_MAX_TRIANGLES", default_max_scene_triangles);
    return n;
}

}  // namespace comp::raster::limits

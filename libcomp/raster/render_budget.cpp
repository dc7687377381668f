// comp::raster — a render's memory, reckoned before it is allocated (raster/render_budget.h).
#include "raster/render_budget.h"

#include <algorithm>

#include "comp/limits.h"
#include "raster/raster.h"
#include "raster/shadow.h"

namespace comp::raster {

void reserve_vertex_stage(const Scene& scene, const std::vector<bool>& chosen, int n_attr) {
    std::size_t triangles = 0, largest = 0;
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        if (!chosen[i]) continue;
        const Mesh& m = *scene.objects[i].mesh;
        triangles += m.triangles.size() + 2;  // a line2d is two
        largest = std::max(largest, m.positions.size());
    }
    // Clipping can cut a triangle into several; most pass whole, so they count once.
    std::size_t per_triangle = sizeof(Triangle) + 3 * std::size_t(n_attr) * sizeof(double);
    std::size_t bytes = checked_add(checked_mul(triangles, per_triangle, "triangles"),
                                    checked_mul(largest, sizeof(ClipVertex), "vertices"), "the vertex stage");
    if (bytes > memory_budget())
        reserve_memory(bytes, scene.source + ": the vertex stage of " + std::to_string(triangles) + " triangles");
}

void reserve_frame(const Scene& scene, const Box& data, bool depth, std::size_t shadow_bytes) {
    std::size_t pixels = std::size_t(data.area()) * ((Image::channels + (depth ? 1 : 0)) * sizeof(float));
    std::size_t bytes = checked_add(pixels, shadow_bytes, "a render");
    if (bytes <= memory_budget()) return;
    std::string what = scene.source + ": a render of " + std::to_string(data.width()) + " x " +
                       std::to_string(data.height()) + " pixels";
    reserve_memory(bytes, shadow_bytes ? what + " and its shadow maps" : what);
}

void reserve_fragments(const Scene& scene, std::size_t fragments, std::size_t bytes_each, int tiles_at_once) {
    const std::size_t per_tile = checked_mul(fragments, bytes_each, "transparent fragments");
    const std::size_t bytes = checked_mul(per_tile, std::size_t(std::max(tiles_at_once, 1)), "transparent fragments");
    if (bytes <= memory_budget()) return;
    reserve_memory(bytes, scene.source + ": order-independent transparency keeping " + std::to_string(fragments) +
                              " fragments in each of " + std::to_string(tiles_at_once) + " tiles at once");
}

std::size_t shadow_map_bytes(const Scene& scene, const Light& l) {
    std::size_t side = std::size_t(l.shadow.size);
    return std::size_t(shadow_map_faces(scene, l)) * side * side * sizeof(float);
}

}  // namespace comp::raster

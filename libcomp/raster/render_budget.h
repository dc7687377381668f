// comp::raster — what a render will allocate because of its scene, checked against the run's
// memory budget (comp/limits.h) before it is allocated, so a scene that cannot fit fails
// with a message naming the scene and what it asked for, never with std::bad_alloc.
#pragma once

#include <cstddef>
#include <vector>

#include "comp/image.h"
#include "raster/scene.h"

namespace comp::raster {

// The vertex stage for the chosen objects (`chosen` has one entry per scene object): the
// largest object's vertices in clip space and every triangle with its n_attr attributes.
void reserve_vertex_stage(const Scene& scene, const std::vector<bool>& chosen, int n_attr);
// The frame's pixels (data window, with depth for the depth pass) and shadow_bytes of shadow maps.
void reserve_frame(const Scene& scene, const Box& data, bool depth, std::size_t shadow_bytes);
// Order-independent transparency keeps every transparent fragment of a tile until the tile
// is composited: `fragments` of `bytes_each`, in each of the `tiles_at_once` tiles drawn in
// parallel. Called before the list grows, so a scene of deep overdraw fails with a message
// naming it rather than std::bad_alloc.
void reserve_fragments(const Scene& scene, std::size_t fragments, std::size_t bytes_each, int tiles_at_once);
// What build_light_shadow() allocates for light l: one or six maps of size x size floats.
std::size_t shadow_map_bytes(const Scene& scene, const Light& l);

}  // namespace comp::raster

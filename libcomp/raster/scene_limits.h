// comp::raster — every limit a scene, its meshes and its textures are held to, with the
// reason for each (docs/limits.md lists them for users). The memory budget of the run
// (comp/limits.h) comes on top: a scene within these limits can still need more memory
// than the machine has, and is then refused with the budget's message before allocating.
#pragma once

#include <cstddef>

#include "comp/raster/render.h"

namespace comp::raster::limits {

// The frame, pixels per side: OpenGL's largest common GL_MAX_VIEWPORT_DIMS / texture size.
inline constexpr int max_frame_side = 16384;
// Samples per pixel: max_samples in comp/raster/render.h (the language's checker uses it too).
// Lights: max_lights in raster/scene.h (GL_MAX_LIGHTS).
inline constexpr int max_frame_samples = max_samples;
// A shadow map's side in texels, as the frame's.
inline constexpr int max_shadow_map_side = 16384;
// A scene file, bytes: a scene of 10,000 objects is about 1 MB; geometry belongs in OBJ files.
inline constexpr std::size_t max_scene_file_bytes = std::size_t(64) << 20;
// Nesting of JSON arrays and objects: a scene needs 6 levels; the limit keeps every
// recursive walk of a value (messages print values) far from the end of the stack.
inline constexpr int max_json_depth = 64;
// Objects in a scene: each costs its own bin in every tile, so 100,000 take minutes;
// stars, and a mesh in an OBJ file, put many shapes in one object.
inline constexpr std::size_t max_objects = 10000;
// Sphere and cylinder tessellation: slices and stacks at most 4096 each, and their product
// at most 262,144 (half a million triangles: some seconds and 300 MB to draw; 1024 x 1024
// took 16 s and 1.1 GB): 512 slices already keep the silhouette of a sphere filling a
// 16384-pixel frame within 0.15 pixel of a circle.
inline constexpr int max_slices = 4096, max_stacks = 4096;
inline constexpr long long max_tessellation = 1 << 18;
// Stars in one stars object: 100,000 (200,000 triangles) fill any sky; a million took 36 s.
inline constexpr int max_stars = 100000;
// A checker texture's side in texels: 4096^2 texels are 256 MiB in float RGBA with mipmaps
// (the checks are sharp at any size; a larger one only costs memory).
inline constexpr int max_checker_side = 4096;
// Squares along a checker's side: more than its texels would only alias.
inline constexpr int max_checker_checks = 4096;
// An image texture's side in texels (decoded images larger than this are refused).
inline constexpr int max_texture_side = 16384;
// Triangles in a scene, all objects together (meshes and built-in shapes): a triangle costs
// about 8 microseconds and 500 bytes to draw, so the default (2,097,152) takes some 16 s
// and 1 GB; the environment variable COMP_MAX_TRIANGLES raises (or lowers) it for a scene
// that needs more (a scanned mesh).
inline constexpr std::size_t default_max_scene_triangles = std::size_t(1) << 21;
std::size_t max_scene_triangles();

}  // namespace comp::raster::limits

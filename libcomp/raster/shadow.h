// comp::raster — shadow mapping, as in the lecture's demo: pass 1 renders the casters' depth
// from the light (perspective for point and spot lights, orthographic for directional ones)
// with glPolygonOffset-style bias; pass 2 (LightShadow::visibility, called while shading)
// maps a fragment into the light's window and compares depths, optionally with PCF.
#pragma once

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include "raster/scene.h"

namespace comp::raster {

// floor(x) for |x| < 2^31 (map coordinates are within the map, or near it): truncation, one
// down where it rounded up; exact, and cheaper than std::floor without SSE4.1.
inline int floor_int(float x) {
    int i = int(x);
    return i - (x < float(i));
}

// One light's depth map and the matrix that takes camera eye coordinates into it.
struct ShadowMap {
    int size = 0;
    int pcf = 1;
    bool linear = false;  // GL_LINEAR depth compare: each comparison weighs the four nearest texels
    struct Free {
        void operator()(float* p) const { std::free(p); }
    };
    // Window depth of the nearest caster (with polygon offset), size x size, rows top first.
    // Allocated in huge pages: a 4096^2 map is 64 MiB, and faulting that in 4 KiB pages on
    // every render costs more than drawing it.
    std::unique_ptr<float[], Free> depth;
    Mat4 eye_to_clip;          // camera eye coordinates -> the light's clip coordinates

    // Where p falls in the map (texel coordinates, window depth); false outside the
    // light's frustum, where the map sees nothing.
    bool project(Vec3 p_eye, float& tx, float& ty, float& z) const {
        Vec4 c = eye_to_clip * Vec4(p_eye, 1.f);
        if (c.w <= 0) return false;  // behind a point/spot light
        float x = c.x / c.w, y = c.y / c.w;
        z = (c.z / c.w + 1.f) * 0.5f;
        // Written so that NaN (from coordinates that overflowed) is outside too.
        if (!(x >= -1 && x <= 1 && y >= -1 && y <= 1 && z <= 1)) return false;
        // The bias matrix of the lecture (0.5 x + 0.5), then texels; rows go down like the map.
        tx = (x + 1.f) * 0.5f * float(size);
        ty = (1.f - y) * 0.5f * float(size);
        return true;
    }
    // One comparison (GL_LEQUAL): 1 lit, 0 in shadow; texels off the map are lit.
    float lit(int i, int j, float z) const {
        return (i < 0 || j < 0 || i >= size || j >= size || z <= depth[std::size_t(j) * size + i]) ? 1.f : 0.f;
    }
    // GL_LINEAR with GL_TEXTURE_COMPARE_MODE: the four comparisons around (tx, ty) weighted
    // bilinearly, as a GL sampler2DShadow with linear filtering returns them.
    float lit_linear(float tx, float ty, float z) const {
        float u = tx - 0.5f, v = ty - 0.5f;
        int i = floor_int(u), j = floor_int(v);
        float a = u - float(i), b = v - float(j);
        return (1 - b) * ((1 - a) * lit(i, j, z) + a * lit(i + 1, j, z)) + b * ((1 - a) * lit(i, j + 1, z) + a * lit(i + 1, j + 1, z));
    }
    // The lit fraction of the pcf x pcf comparisons around (tx, ty), one texel apart (each
    // nearest, or linear as above).
    float filtered(float tx, float ty, float z) const {
        int i0 = floor_int(tx - 0.5f * float(pcf) + 0.5f), j0 = floor_int(ty - 0.5f * float(pcf) + 0.5f);
        float sum = 0;
        if (linear) {
            float h = 0.5f * float(pcf - 1);
            for (int j = 0; j < pcf; ++j)
                for (int i = 0; i < pcf; ++i) sum += lit_linear(tx + float(i) - h, ty + float(j) - h, z);
        } else if (i0 >= 0 && j0 >= 0 && i0 + pcf <= size && j0 + pcf <= size) {
            // All on the map (nearly every fragment): the same comparisons in the same order,
            // without testing each texel's bounds.
            for (int j = j0; j < j0 + pcf; ++j) {
                const float* row = depth.get() + std::size_t(j) * size + i0;
                for (int i = 0; i < pcf; ++i) sum += z <= row[i] ? 1.f : 0.f;
            }
        } else {
            for (int j = j0; j < j0 + pcf; ++j)
                for (int i = i0; i < i0 + pcf; ++i) sum += lit(i, j, z);
        }
        return sum / float(pcf * pcf);
    }
};

// A light's shadow: one map (directional and spot lights, and point lights outside the
// scene's bounding sphere, aimed at it), or the six 90-degree faces of a cube map (a point
// light inside the scene, which must see all around).
struct LightShadow {
    std::vector<ShadowMap> faces;

    // 1 lit, 0 in shadow; points no face sees are lit.
    float visibility(Vec3 p_eye) const {
        float tx, ty, z;
        for (const ShadowMap& f : faces)
            if (f.project(p_eye, tx, ty, z)) return f.filtered(tx, ty, z);
        return 1.f;
    }
};

// How many maps build_light_shadow() makes for l: 6 for a cube map, else 1.
int shadow_map_faces(const Scene& scene, const Light& l);
// Renders light l's map(s) from every object with cast_shadows, in parallel on `arena`.
LightShadow build_light_shadow(const Scene& scene, const Light& l, tbb::task_arena& arena);

}  // namespace comp::raster

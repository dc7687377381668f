// comp::raster — shadow mapping, as in the lecture's demo: pass 1 renders the casters' depth
// from the light (perspective for point and spot lights, orthographic for directional ones)
// with glPolygonOffset-style bias; pass 2 (ShadowMap::visibility, called while shading)
// maps a fragment into the light's window and compares depths, optionally with PCF.
#pragma once

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include "raster/scene.h"

namespace comp::raster {

// One light's depth map and the matrix that takes camera eye coordinates into it.
struct ShadowMap {
    int size = 0;
    int pcf = 1;
    struct Free {
        void operator()(float* p) const { std::free(p); }
    };
    // Window depth of the nearest caster (with polygon offset), size x size, rows top first.
    // Allocated in huge pages: a 4096^2 map is 64 MiB, and faulting that in 4 KiB pages on
    // every render costs more than drawing it.
    std::unique_ptr<float[], Free> depth;
    Mat4 eye_to_clip;          // camera eye coordinates -> the light's clip coordinates

    // The lit fraction of the pcf x pcf texels around p's position in the map.
    float visibility(Vec3 p_eye) const {
        Vec4 c = eye_to_clip * Vec4(p_eye, 1.f);
        if (c.w <= 0) return 1.f;  // behind a point/spot light: outside its frustum
        float x = c.x / c.w, y = c.y / c.w, z = (c.z / c.w + 1.f) * 0.5f;
        if (x < -1 || x > 1 || y < -1 || y > 1 || z > 1) return 1.f;  // the map sees nothing there
        // The bias matrix of the lecture (0.5 x + 0.5), then texels; rows go down like the map.
        float tx = (x + 1.f) * 0.5f * float(size), ty = (1.f - y) * 0.5f * float(size);
        int i0 = int(std::floor(tx - 0.5f * float(pcf) + 0.5f)), j0 = int(std::floor(ty - 0.5f * float(pcf) + 0.5f));
        int lit = 0;
        for (int j = j0; j < j0 + pcf; ++j)
            for (int i = i0; i < i0 + pcf; ++i) {
                if (i < 0 || j < 0 || i >= size || j >= size || z <= depth[std::size_t(j) * size + i]) ++lit;
            }
        return float(lit) / float(pcf * pcf);
    }
};

// Renders light l's map from every object with cast_shadows, in parallel on `arena`.
ShadowMap build_shadow_map(const Scene& scene, const Light& l, tbb::task_arena& arena);

}  // namespace comp::raster

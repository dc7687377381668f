// comp::raster — the fixed-function lighting formula, texture environment and fog.
#include "raster/shade.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace comp::raster {

LitTerms lit_terms(const Scene& scene, const Material& m) {
    LitTerms t;
    t.base = m.emissive + m.ambient * scene.global_ambient;
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        t.ambient[i] = m.ambient * l.ambient;
        t.diffuse[i] = m.diffuse * l.diffuse;
        t.specular[i] = m.specular * l.specular;
        t.shiny[i] = t.specular[i].x != 0 || t.specular[i].y != 0 || t.specular[i].z != 0;
    }
    t.shininess = m.shininess;
    return t;
}

COMP_RASTER_HOT Lighting light_fragment(const Scene& scene, const LitTerms& m, Vec3 p, Vec3 n) {
    LightingLanes<float> l;
    light_lanes<float>(scene, m, {p.x, p.y, p.z}, {n.x, n.y, n.z}, l);
    Lighting out;
    out.ambient = {l.ambient.x, l.ambient.y, l.ambient.z};
    for (std::size_t i = 0; i < scene.lights.size(); ++i) out.direct[i] = {l.direct[i].x, l.direct[i].y, l.direct[i].z};
    return out;
}

Vec4 apply_texture(TexEnv env, Vec3 env_color, Vec3 c, float a, Vec4 t) {
    V3<float> r{c.x, c.y, c.z};
    texture_env<float>(env, env_color, r, a, {t.x, t.y, t.z}, t.w);
    return {r.x, r.y, r.z, a};
}

}  // namespace comp::raster

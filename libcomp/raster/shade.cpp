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
    // The GL formulas are written for straight texel colours Ct = t.rgb / t.a.
    Vec3 tc{t.x, t.y, t.z};
    Vec3 ts = t.w > 0 ? tc * (1.f / t.w) : Vec3{0.f};
    switch (env) {
        case TexEnv::Replace: return {ts, t.w};
        case TexEnv::Modulate: return {c * ts, a * t.w};
        case TexEnv::Decal: return {c * (1.f - t.w) + tc, a};  // Ct * At = the premultiplied texel
        case TexEnv::Blend: return {c * (Vec3{1.f} - ts) + env_color * ts, a * t.w};
    }
    return {c, a};
}

float fog_factor(const Fog& fog, float d) {
    float f = 1.f;
    switch (fog.mode) {
        case FogMode::None: return 1.f;
        case FogMode::Linear: f = (fog.end - d) / (fog.end - fog.start); break;
        case FogMode::Exp: f = std::exp(-fog.density * d); break;
        case FogMode::Exp2: f = std::exp(-(fog.density * d) * (fog.density * d)); break;
    }
    return std::clamp(f, 0.f, 1.f);
}

}  // namespace comp::raster

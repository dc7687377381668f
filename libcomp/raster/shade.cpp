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
    Lighting out;
    out.ambient = m.base;
    Vec3 v{0.f};
    bool have_v = false;  // the view vector, only where a light has a specular term
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        Vec3 L;
        float att = 1.f, spot = 1.f;
        if (l.type == LightType::Directional) {
            L = l.direction_eye;
        } else {
            Vec3 to_light = l.position_eye - p;
            float d = length(to_light);
            L = d > 0 ? to_light * (1.f / d) : Vec3{0, 0, 1};
            att = 1.f / (l.k0 + l.k1 * d + l.k2 * d * d);
            if (l.type == LightType::Spot) {
                // The angle between the spot axis and the ray from the light to p.
                float c = dot(-L, l.direction_eye);
                spot = c < l.cos_cutoff ? 0.f : std::pow(std::max(c, 0.f), l.exponent);
            }
        }
        float k = att * spot;
        out.ambient += k * m.ambient[i];
        float ndotl = dot(n, L);
        Vec3 direct{0.f};
        if (ndotl > 0) {
            direct = ndotl * m.diffuse[i];
            // A black specular term adds exactly +0: skipped with its half vector and pow.
            if (m.shiny[i]) {
                if (!have_v) v = normalize(-p), have_v = true;  // local viewer: the eye is at the origin
                Vec3 h = normalize(L + v);
                float ndoth = std::max(dot(n, h), 0.f);
                direct += std::pow(ndoth, m.shininess) * m.specular[i];
            }
        }
        out.direct[i] = k * direct;
    }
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

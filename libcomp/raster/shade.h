// comp::raster — OpenGL's fixed-function lighting, texturing and fog, per vertex or per
// fragment. Lighting happens in eye coordinates with a local viewer:
//
//   c = e + a * a_global + sum_i att_i * spot_i * (a * a_i + max(n.L, 0) * d * d_i
//                                                  + f_i * max(n.h, 0)^s * s * s_i)
//
// with L the unit vector to light i, h = normalize(L + v), v the unit vector to the eye,
// f_i = 1 if n.L > 0 else 0, att_i = 1 / (k0 + k1 d + k2 d^2) (1 for directional lights) and
// spot_i = max(-L.dir, 0)^exponent inside the cutoff cone, 0 outside (1 for non-spots).
// The sum is split into the part a shadow cannot remove (emission and ambient terms) and one
// "direct" part per light (diffuse + specular), because a fragment in light i's shadow keeps
// only light i's ambient term.
#pragma once

#include "raster/lanes.h"
#include "raster/scene.h"

// The templates below are inlined, as everything of lanes.h (see there on -Wpsabi).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace comp::raster {

struct Lighting {
    Vec3 ambient;                     // e + a*a_global + sum att*spot*a*a_i
    std::array<Vec3, max_lights> direct;  // att*spot*(diffuse + specular) of each light (those of the scene)
};

// What every fragment of one material shares: its products with each light's colours,
// formed once per object rather than per fragment (the same products, so the same result).
struct LitTerms {
    Vec3 base;                              // e + a * a_global
    std::array<Vec3, max_lights> ambient;   // a * a_i
    std::array<Vec3, max_lights> diffuse;   // d * d_i
    std::array<Vec3, max_lights> specular;  // s * s_i
    std::array<bool, max_lights> shiny;     // s * s_i is not black: the half vector is needed
    float shininess = 0.f;
};
LitTerms lit_terms(const Scene& scene, const Material& m);

// The lighting formula above for one fragment (F = float) or eight (F = F8, lanes.h): the
// one place it is written. p and n in eye coordinates; n must be unit length.
template <class F>
struct LightingLanes {
    V3<F> ambient;
    std::array<V3<F>, max_lights> direct;
};

template <class F>
[[gnu::always_inline]] inline void light_lanes(const Scene& scene, const LitTerms& m, const V3<F>& p, const V3<F>& n,
                                               LightingLanes<F>& out) {
    const F zero{}, one = broadcast<F>(1.f);
    out.ambient = broadcast3<F>(m.base);
    V3<F> v{zero, zero, zero};
    bool have_v = false;  // the view vector, only where a light has a specular term
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        V3<F> L;
        F att = one, spot = one;
        if (l.type == LightType::Directional) {
            L = broadcast3<F>(l.direction_eye);
        } else {
            V3<F> to_light = broadcast3<F>(l.position_eye) - p;
            F d = length(to_light);
            L = select3(d > zero, to_light * (one / d), V3<F>{zero, zero, one});
            att = one / (broadcast<F>(l.k0) + broadcast<F>(l.k1) * d + broadcast<F>(l.k2) * d * d);
            if (l.type == LightType::Spot) {
                // The angle between the spot axis and the ray from the light to p.
                F c = dot(-L, broadcast3<F>(l.direction_eye));
                // An exponent of 0 gives exactly 1 (std::pow(x, 0) is 1 for every x).
                F s = l.exponent == 0 ? one : lane_pow(lane_max(c, zero), l.exponent);
                spot = select(c < broadcast<F>(l.cos_cutoff), zero, s);
            }
        }
        F k = att * spot;
        out.ambient = out.ambient + k * broadcast3<F>(m.ambient[i]);
        F ndotl = dot(n, L);
        V3<F> direct = ndotl * broadcast3<F>(m.diffuse[i]);
        // A black specular term adds exactly +0: skipped with its half vector and pow.
        if (m.shiny[i]) {
            if (!have_v) v = normalize(-p), have_v = true;  // local viewer: the eye is at the origin
            V3<F> h = normalize(L + v);
            F ndoth = lane_max(dot(n, h), zero);
            direct = direct + lane_pow(ndoth, m.shininess) * broadcast3<F>(m.specular[i]);
        }
        out.direct[i] = k * select3(ndotl > zero, direct, V3<F>{zero, zero, zero});
    }
}

Lighting light_fragment(const Scene& scene, const LitTerms& m, Vec3 p, Vec3 n);
inline Lighting light_fragment(const Scene& scene, const Material& m, Vec3 p, Vec3 n) {
    return light_fragment(scene, lit_terms(scene, m), p, n);
}

// Rec. 709 luminance of a linear colour: how "much light" a colour is, for the shadow pass.
inline float luminance(Vec3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

// Each channel clamped to [0, 1], as GL's fixed function clamps a lit colour.
template <class F>
[[gnu::always_inline]] inline V3<F> clamp01(const V3<F>& c) {
    const F zero{}, one = broadcast<F>(1.f);
    auto k = [&](F x) { return select(x < zero, zero, select(x > one, one, x)); };
    return {k(c.x), k(c.y), k(c.z)};
}
inline Vec3 clamp01(Vec3 c) {
    V3<float> r = clamp01(V3<float>{c.x, c.y, c.z});
    return {r.x, r.y, r.z};
}

// OpenGL's texture environment on a straight colour (c, a) with a premultiplied texel
// (tc, ta), in place, for one fragment or eight.
template <class F>
[[gnu::always_inline]] inline void texture_env(TexEnv env, Vec3 env_color, V3<F>& c, F& a, const V3<F>& tc, F ta) {
    const F zero{}, one = broadcast<F>(1.f);
    // The GL formulas are written for straight texel colours Ct = t.rgb / t.a.
    const V3<F> ts = select3(ta > zero, tc * (one / ta), V3<F>{zero, zero, zero});
    switch (env) {
        case TexEnv::Replace: c = ts, a = ta; return;
        case TexEnv::Modulate: c = c * ts, a = a * ta; return;
        case TexEnv::Decal: c = c * (one - ta) + tc; return;  // Ct * At = the premultiplied texel
        case TexEnv::Blend:
            c = c * (broadcast3<F>(Vec3{1.f}) - ts) + broadcast3<F>(env_color) * ts, a = a * ta;
            return;
    }
}
Vec4 apply_texture(TexEnv env, Vec3 env_color, Vec3 c, float a, Vec4 t);

// The fog blend factor f (1 = no fog) at eye distance d, for one fragment or eight.
template <class F>
[[gnu::always_inline]] inline F fog_factor(const Fog& fog, F d) {
    const F zero{}, one = broadcast<F>(1.f);
    F f = one;
    switch (fog.mode) {
        case FogMode::None: return one;
        case FogMode::Linear: f = (broadcast<F>(fog.end) - d) / broadcast<F>(fog.end - fog.start); break;
        case FogMode::Exp: f = lane_exp(broadcast<F>(-fog.density) * d); break;
        case FogMode::Exp2: {
            F x = broadcast<F>(fog.density) * d;
            f = lane_exp(-x * x);
            break;
        }
    }
    return select(f < zero, zero, select(one < f, one, f));  // std::clamp(f, 0, 1)
}

}  // namespace comp::raster

#pragma GCC diagnostic pop

// comp::raster — shadow-map construction (pass 1 of the shadow-mapping demo).
#include "raster/shadow.h"

#include <sys/mman.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <new>
#include <numbers>

#include "raster/raster.h"

namespace comp::raster {

namespace {
constexpr float depth_unit = 1.f / 16777216.f;  // glPolygonOffset's r: as for a 24-bit depth buffer
constexpr int band_rows = 32;                   // rows of the map one task renders

std::unique_ptr<float[], ShadowMap::Free> allocate_depth(std::size_t n) {
    constexpr std::size_t huge = std::size_t(2) << 20;
    std::size_t bytes = (n * sizeof(float) + huge - 1) / huge * huge;
    void* p = std::aligned_alloc(huge, bytes);
    if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return std::unique_ptr<float[], ShadowMap::Free>(static_cast<float*>(p));
}

// A bounding sphere of every object in world space: what a light's shadow frustum must see.
void scene_sphere(const Scene& s, Vec3& centre, float& radius) {
    Vec3 lo{std::numeric_limits<float>::infinity()}, hi{-std::numeric_limits<float>::infinity()};
    for (const Object& o : s.objects) {
        Vec3 a, b;
        object_bounds(o, a, b);
        for (int c = 0; c < 8; ++c) {
            Vec3 p = o.model.point({(c & 1) ? b.x : a.x, (c & 2) ? b.y : a.y, (c & 4) ? b.z : a.z});
            for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
        }
    }
    centre = (lo + hi) * 0.5f;
    radius = std::max(1e-3f, length(hi - lo) * 0.5f);
}

// Pass 1 for one view of the light: casters' depth, polygon offset on.
ShadowMap render_map(const Scene& s, const ShadowSettings& ss, const Mat4& lv, const Mat4& lp, tbb::task_arena& arena) {
    ShadowMap map;
    map.size = ss.size;
    map.pcf = ss.pcf;
    map.linear = ss.linear;
    map.eye_to_clip = lp * lv * inverse(s.camera.view);
    map.depth = allocate_depth(std::size_t(ss.size) * ss.size);
    std::fill_n(map.depth.get(), std::size_t(ss.size) * ss.size, 1.f);  // cleared like glClearDepth(1)

    // Pass 1 of the shadow-mapping demo: casters' depth from the light, polygon offset on.
    TriangleList list;
    list.n_attr = 0;
    Viewport vp{ss.size, ss.size};
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
        const Object& o = s.objects[i];
        if (!o.cast_shadows || o.is_line2d) continue;
        Mat4 mvp = lp * lv * o.model;
        const Mesh& m = *o.mesh;
        for (const auto& tri : m.triangles) {
            ClipVertex t[3];
            for (int k = 0; k < 3; ++k) t[k].clip = mvp * Vec4(m.positions[tri[k]], 1.f);
            emit_triangle(list, t, vp, Cull::None, int(i));
        }
    }
    std::vector<float> offset(list.tris.size());
    for (std::size_t i = 0; i < list.tris.size(); ++i)
        offset[i] = ss.bias_factor * depth_slope(list.tris[i]) + ss.bias_units * depth_unit;
    int bands = (ss.size + band_rows - 1) / band_rows;
    arena.execute([&] {
        tbb::parallel_for(0, bands, [&](int band) {
            Box box{0, band * band_rows, ss.size, std::min(ss.size, (band + 1) * band_rows)};
            for (std::size_t i = 0; i < list.tris.size(); ++i) {
                const Triangle& t = list.tris[i];
                scan(t, box, int(subpixel / 2), int(subpixel / 2), [&](int px, int py, auto e0, auto e1, auto e2) {
                    float z = depth_at(t, e0, e1, e2) + offset[i];
                    float& dst = map.depth[std::size_t(py) * ss.size + px];
                    if (z < dst) dst = z;
                });
            }
        });
    });
    return map;
}

// A point light inside the scene's bounding sphere, with no fov or view given, needs a cube map.
bool needs_cube_map(const Light& l, Vec3 centre, float r) {
    return l.type == LightType::Point && l.shadow.fov <= 0 && !l.shadow.has_at && length(centre - l.position_world) <= r;
}

// gluLookAt's up for a map looking along dir: the scene's `up` when it gives one that is not
// along dir, else world +Y (or +X when looking nearly straight up or down).
Vec3 map_up(const ShadowSettings& ss, Vec3 dir) {
    Vec3 d = normalize(dir);
    if (ss.has_up && length(cross(d, normalize(ss.up_world))) > 1e-3f) return ss.up_world;
    return std::abs(d.y) > 0.99f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
}

// The field of view of a point light's single map looking along dir: given, or the cone
// that holds the scene's sphere (90 degrees when the light is inside it).
float point_fov(const ShadowSettings& ss, Vec3 dir, Vec3 to_centre, float r) {
    if (ss.fov > 0) return ss.fov;
    float d = length(to_centre);
    if (d <= r) return 90.f;
    // How far off the centre the map looks (0 when it is aimed there).
    double off = ss.has_at ? std::acos(std::clamp(double(dot(normalize(dir), to_centre * (1.f / d))), -1.0, 1.0)) : 0.0;
    double half = off + std::asin(double(r / d));
    return std::min(170.f, float(2.0 * half * 180.0 / std::numbers::pi) * 1.05f);
}

}  // namespace

int shadow_map_faces(const Scene& s, const Light& l) {
    Vec3 centre;
    float r;
    scene_sphere(s, centre, r);
    return needs_cube_map(l, centre, r) ? 6 : 1;
}

LightShadow build_light_shadow(const Scene& s, const Light& l, tbb::task_arena& arena) {
    const ShadowSettings& ss = l.shadow;
    Vec3 centre;
    float r;
    scene_sphere(s, centre, r);
    auto up_for = [&](Vec3 dir) { return map_up(ss, dir); };
    LightShadow shadow;
    if (l.type == LightType::Directional) {
        // An orthographic box around the scene, looking along the light's rays.
        Vec3 eye = centre + l.direction_world * (2.f * r);
        Mat4 lv = look_at(eye, centre, up_for(l.direction_world));
        float n = ss.near > 0 ? ss.near : r * 0.5f, fa = ss.far > 0 ? ss.far : r * 3.5f;
        Mat4 lp = ss.has_frustum ? ortho(ss.frustum[0], ss.frustum[1], ss.frustum[2], ss.frustum[3], n, fa)
                                 : ortho(-r, r, -r, r, n, fa);
        shadow.faces.push_back(render_map(s, ss, lv, lp, arena));
        return shadow;
    }
    float d = length(centre - l.position_world);
    float fa = ss.far > 0 ? ss.far : d + r;
    if (needs_cube_map(l, centre, r)) {
        // Inside the scene: a cube map, six 90-degree frusta that tile all directions.
        float n = ss.near > 0 ? ss.near : fa * 1e-3f;
        const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (const Vec3& a : axes)
            shadow.faces.push_back(render_map(s, ss, look_at(l.position_world, l.position_world + a, up_for(a)),
                                              perspective(90.f, 1.f, n, fa), arena));
        return shadow;
    }
    // A spot looks along its axis; a point light at the scene's `at`, or at the scene's centre.
    Vec3 dir = l.type == LightType::Spot ? l.direction_world
               : ss.has_at            ? ss.at_world - l.position_world
                                      : centre - l.position_world;
    if (length(dir) == 0) dir = {0, -1, 0};
    Mat4 lv = look_at(l.position_world, l.position_world + dir, up_for(dir));
    // A spot's cone, or the cone from a point light that just holds the scene's sphere.
    float fov = l.type == LightType::Spot ? (ss.fov > 0 ? ss.fov : std::min(170.f, 2.f * l.cutoff))
                                          : point_fov(ss, dir, centre - l.position_world, r);
    float n = ss.near > 0 ? ss.near : std::max(fa * 1e-3f, d - r);
    shadow.faces.push_back(render_map(s, ss, lv, perspective(fov, 1.f, n, fa), arena));
    return shadow;
}

}  // namespace comp::raster

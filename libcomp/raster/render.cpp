// comp::raster — rendering a scene: the vertex stage, then the tiled fragment stage with its
// passes, transparency and supersampling (shadow maps come from shadow.cpp when needed).
//
// Anti-aliasing is supersampling done as OpenGL's accumulation-buffer technique: the scene
// is drawn once per sample offset (each drawing the plain aliased GL result at that offset)
// and the premultiplied results are averaged, so coverage becomes alpha exactly and edges
// composite over any background without a halo. Each tile of the result runs all its
// sample passes in cache-sized buffers, and tiles run in parallel (TBB).
//
// One sample pass, per tile:
//   1. opaque objects (scene order) into a visibility buffer: depth test LESS, depth write;
//      then every visible sample is shaded exactly once;
//   2. transparent objects blended with premultiplied `over`, either sorted back to front
//      (closed ones far faces first, then near faces) or order-independent (the fragments
//      of each sample sorted by depth, then composited);
//   3. the pass's colour is added into the tile's accumulator.
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/raster.h"
#include "raster/render_budget.h"
#include "raster/scene.h"
#include "raster/shade.h"
#include "raster/shadow.h"
#include "raster/texture.h"

namespace comp::raster {

std::optional<Pass> find_pass(std::string_view name) {
    if (name == "color") return Pass::Color;
    if (name == "shadow") return Pass::Shadow;
    if (name == "matte") return Pass::Matte;
    if (name == "depth") return Pass::Depth;
    return std::nullopt;
}

std::string_view pass_name(Pass pass) {
    switch (pass) {
        case Pass::Color: return "color";
        case Pass::Shadow: return "shadow";
        case Pass::Matte: return "matte";
        case Pass::Depth: return "depth";
    }
    return "color";
}

namespace {

// The vertex attributes every fragment gets (eye space).
enum : int {
    a_pos = 0,      // eye-space position (3)
    a_nrm = 3,      // eye-space unit normal (3)
    a_uv = 6,       // texture coordinates after the texture matrix (2)
    a_col = 8,      // vertex colour, straight RGBA (4)
    a_amb = 12,     // Gouraud/flat: the lighting's ambient part (3)
    a_direct = 15,  // Gouraud/flat: each light's direct part (3 per light)
};

constexpr int tile_size = 32;  // pixels; a tile's sample buffers stay in L2

struct DrawObject {
    const Object* obj = nullptr;
    std::uint32_t begin = 0, end = 0;  // its triangles in the frame's list
    float sort_z = 0;                  // eye z of its bounds' centre; more negative is farther
};

struct Item {
    int object;  // index into Frame::objects
    Cull cull;
};

struct Frame {
    const Scene* scene = nullptr;
    Pass pass = Pass::Color;
    Viewport vp;
    std::vector<DrawObject> objects;  // the chosen objects, scene order
    TriangleList list;
    std::vector<LightShadow> maps;
    std::vector<int> map_of_light;    // index into maps per scene light, -1 without a map
    std::vector<bool> measured;       // shadow pass: lights whose loss is measured
    std::vector<std::array<int, 2>> pattern;
    std::vector<int> opaque;          // visibility-buffer objects, in scene order
    std::vector<Item> transparent;    // blended objects in drawing order
    bool oit = false;
};

bool passes_cull(Cull c, bool front) { return c == Cull::None || (c == Cull::Back ? front : !front); }

Mat4 normal_matrix(const Mat4& mv) { return transpose(inverse(mv)); }

// Vertex stage for the camera: eye-space attributes (and Gouraud/flat lighting) per vertex,
// then clip coordinates, assembled into triangles and clipped.
void build_object(const Frame& f, const Object& o, int index, DrawObject& d, TriangleList& list) {
    const Scene& s = *f.scene;
    const Mat4& view = s.camera.view;
    const Mat4& proj = s.camera.projection;
    Mat4 mv = view * o.model;
    Mat4 nm = normal_matrix(mv);
    d.obj = &o;
    d.begin = std::uint32_t(list.tris.size());
    Vec3 lo, hi;
    object_bounds(o, lo, hi);
    d.sort_z = mv.point((lo + hi) * 0.5f).z;
    const int nl = int(s.lights.size());
    const bool vertex_light = f.pass == Pass::Color && o.lit && o.shading != Shading::Phong;

    if (o.is_line2d) {
        // A wide line: a rectangle `width` pixels across, built in clip space (ortho: w = 1).
        Vec4 c0 = proj * (mv * Vec4(o.line_from, 1.f)), c1 = proj * (mv * Vec4(o.line_to, 1.f));
        float dx = (c1.x - c0.x) * 0.5f * float(f.vp.width), dy = (c1.y - c0.y) * 0.5f * float(f.vp.height);
        float len = std::hypot(dx, dy);
        if (len == 0) {
            d.end = d.begin;
            return;
        }
        float h = 0.5f * o.line_width;
        // The left normal in pixels, back to clip units per axis.
        Vec4 off{-dy / len * h * 2.f / float(f.vp.width), dx / len * h * 2.f / float(f.vp.height), 0, 0};
        Mat4 inv_proj = inverse(proj);
        Vec4 corner[4] = {
            {c0.x - off.x, c0.y - off.y, c0.z, c0.w}, {c1.x - off.x, c1.y - off.y, c1.z, c1.w},
            {c1.x + off.x, c1.y + off.y, c1.z, c1.w}, {c0.x + off.x, c0.y + off.y, c0.z, c0.w}};
        ClipVertex cv[4];
        const float uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int i = 0; i < 4; ++i) {
            cv[i].clip = corner[i];
            Vec4 e = inv_proj * corner[i];
            cv[i].attr[a_pos] = e.x / e.w, cv[i].attr[a_pos + 1] = e.y / e.w, cv[i].attr[a_pos + 2] = e.z / e.w;
            cv[i].attr[a_nrm + 2] = 1.f;
            cv[i].attr[a_uv] = uv[i][0], cv[i].attr[a_uv + 1] = uv[i][1];
            for (int k = 0; k < 4; ++k) cv[i].attr[a_col + k] = 1.f;
        }
        ClipVertex t0[3] = {cv[0], cv[1], cv[2]}, t1[3] = {cv[0], cv[2], cv[3]};
        emit_triangle(list, t0, f.vp, Cull::None, index);
        emit_triangle(list, t1, f.vp, Cull::None, index);
        d.end = std::uint32_t(list.tris.size());
        return;
    }

    const Mesh& m = *o.mesh;
    std::vector<ClipVertex> verts(m.positions.size());
    for (std::size_t i = 0; i < verts.size(); ++i) {
        ClipVertex& v = verts[i];
        Vec3 p = mv.point(m.positions[i]);
        Vec3 n = normalize(nm.vector(m.normals[i]));
        v.clip = proj * Vec4(p, 1.f);
        v.attr[a_pos] = p.x, v.attr[a_pos + 1] = p.y, v.attr[a_pos + 2] = p.z;
        v.attr[a_nrm] = n.x, v.attr[a_nrm + 1] = n.y, v.attr[a_nrm + 2] = n.z;
        Vec2 uv = m.uvs[i];
        if (o.texture) {
            Vec4 t = o.texture->matrix * Vec4(uv.x, uv.y, 0.f, 1.f);
            uv = {t.x / t.w, t.y / t.w};
        }
        v.attr[a_uv] = uv.x, v.attr[a_uv + 1] = uv.y;
        for (int k = 0; k < 4; ++k) v.attr[a_col + k] = m.colors[i][k];
        if (vertex_light) {
            Lighting l = light_fragment(s, o.material, p, n);
            for (int k = 0; k < 3; ++k) v.attr[a_amb + k] = l.ambient[k];
            for (int j = 0; j < nl; ++j)
                for (int k = 0; k < 3; ++k) v.attr[a_direct + 3 * j + k] = l.direct[j][k];
        }
    }
    for (const auto& tri : m.triangles) {
        ClipVertex t[3] = {verts[tri[0]], verts[tri[1]], verts[tri[2]]};
        if (o.shading == Shading::Flat) {
            // GL_FLAT: the whole triangle takes the provoking (last) vertex's lighting (and
            // normal, for the shadow pass); position, texture and vertex colour still vary.
            for (int i = 0; i < 2; ++i) {
                for (int k = a_nrm; k < a_uv; ++k) t[i].attr[k] = t[2].attr[k];
                for (int k = a_amb; k < list.n_attr; ++k) t[i].attr[k] = t[2].attr[k];
            }
        }
        emit_triangle(list, t, f.vp, Cull::None, index);
    }
    d.end = std::uint32_t(list.tris.size());
}

// ---- Fragment shading ---------------------------------------------------------------------

float opacity(const Object& o, const float* a) {
    float va = a[a_col + 3];
    return o.lit ? o.alpha : o.color.w * o.alpha * va;
}

Pixel shade(const Frame& f, const Triangle& t, std::int64_t sx, std::int64_t sy) {
    const DrawObject& d = f.objects[std::size_t(t.object)];
    const Object& o = *d.obj;
    const Scene& s = *f.scene;
    // Only the attributes this fragment reads: per-vertex lighting exists only for Gouraud
    // and flat objects in the colour pass.
    float a[max_attrs];
    bool vertex_lit = f.pass == Pass::Color && o.lit && o.shading != Shading::Phong;
    interpolate(f.list, t, double(sx), double(sy), 0, vertex_lit ? f.list.n_attr : std::min(f.list.n_attr, int(a_amb)), a);
    Vec3 p{a[a_pos], a[a_pos + 1], a[a_pos + 2]};

    if (f.pass == Pass::Matte) {
        float al = opacity(o, a);
        return {al, al, al, al};
    }
    if (f.pass == Pass::Shadow) {
        // alpha = 1 - lit / unshadowed luminance of the lighting, where "lit" loses only the
        // measured lights' shadowed direct light: then plate * (1 - alpha), i.e. `shadow over
        // plate`, has the luminance of the shadowed picture wherever the plate is the
        // unshadowed one.
        if (!o.lit || !o.receive_shadows) return {0, 0, 0, 0};
        Vec3 n = normalize({a[a_nrm], a[a_nrm + 1], a[a_nrm + 2]});
        Lighting l = light_fragment(s, o.material, p, n);
        Vec3 unshadowed = l.ambient, lost{0.f};
        for (std::size_t i = 0; i < s.lights.size(); ++i) {
            unshadowed += l.direct[i];
            if (f.measured[i] && f.map_of_light[i] >= 0)
                lost += (1.f - f.maps[std::size_t(f.map_of_light[i])].visibility(p)) * l.direct[i];
        }
        float total = luminance(unshadowed);
        return {0, 0, 0, total > 0 ? luminance(lost) / total : 0.f};
    }

    // Pass::Color.
    Vec3 c;
    float al;
    if (o.lit) {
        Lighting l;
        if (o.shading == Shading::Phong) {
            Vec3 n = normalize({a[a_nrm], a[a_nrm + 1], a[a_nrm + 2]});
            l = light_fragment(s, o.material, p, n);
        } else {
            l.ambient = {a[a_amb], a[a_amb + 1], a[a_amb + 2]};
            for (std::size_t i = 0; i < s.lights.size(); ++i)
                l.direct[i] = {a[a_direct + 3 * i], a[a_direct + 3 * i + 1], a[a_direct + 3 * i + 2]};
        }
        c = l.ambient;
        for (std::size_t i = 0; i < s.lights.size(); ++i) {
            float vis = 1.f;
            if (o.receive_shadows && f.map_of_light[i] >= 0) vis = f.maps[std::size_t(f.map_of_light[i])].visibility(p);
            c += vis * l.direct[i];
        }
        al = o.alpha;
    } else {
        c = Vec3{o.color.x, o.color.y, o.color.z} * Vec3{a[a_col], a[a_col + 1], a[a_col + 2]};
        al = opacity(o, a);
    }
    Pixel out;
    Vec4 tex{1, 1, 1, 1};
    if (o.texture) {
        // Screen-space derivatives of s,t: the same rational interpolant one pixel over.
        float uv[2], ux[2], uy[2];
        interpolate(f.list, t, double(sx), double(sy), a_uv, 2, uv);
        interpolate(f.list, t, double(sx + subpixel), double(sy), a_uv, 2, ux);
        interpolate(f.list, t, double(sx), double(sy + subpixel), a_uv, 2, uy);
        TexDerivs dv{ux[0] - uv[0], ux[1] - uv[1], uy[0] - uv[0], uy[1] - uv[1]};
        tex = sample_texture(*o.texture, uv[0], uv[1], dv);
    }
    if (o.premultiplied) {
        // (c, a) already multiplied: scaled by the vertex colour and the opacity as a whole.
        float va = a[a_col + 3];
        Vec4 pc{o.color.x * a[a_col] * va, o.color.y * a[a_col + 1] * va, o.color.z * a[a_col + 2] * va, o.color.w * va};
        if (o.texture) {
            if (o.texture->env == TexEnv::Replace) pc = tex;
            else pc = {pc.x * tex.x, pc.y * tex.y, pc.z * tex.z, pc.w * tex.w};
        }
        out = {pc.x * o.alpha, pc.y * o.alpha, pc.z * o.alpha, pc.w * o.alpha};
    } else {
        if (o.texture) {
            Vec4 r = apply_texture(o.texture->env, o.texture->env_color, c, al, tex);
            c = r.xyz();
            al = r.w;
        }
        out = {c.x * al, c.y * al, c.z * al, al};  // the fragment output (alpha * rgb, alpha)
    }
    if (s.fog.mode != FogMode::None) {
        // Fog in premultiplied form: f * C + (1 - f) * C_fog, both weighted by alpha.
        float ff = fog_factor(s.fog, length(p));
        for (int k = 0; k < 3; ++k) out[k] = ff * out[k] + (1.f - ff) * s.fog.color[k] * out[3];
    }
    return out;
}

// ---- The tile loop ------------------------------------------------------------------------

struct Fragment {
    int pixel;
    float z;
    std::uint32_t order;  // drawing order, which breaks depth ties as sorted drawing does
    Pixel c;
};

struct TileResult {
    std::vector<float> acc;   // 4 floats per pixel: the sum over samples
    std::vector<float> zmin;  // depth pass
};

void render_tile(const Frame& f, const Box& tile, float* out_rgba, int out_stride, float* out_z) {
    const int tw = tile.width(), th = tile.height(), np = tw * th;
    // Bin the triangles once: only those whose bounds meet the tile, per object.
    std::vector<std::vector<std::uint32_t>> bins(f.objects.size());
    for (std::size_t oi = 0; oi < f.objects.size(); ++oi)
        for (std::uint32_t i = f.objects[oi].begin; i < f.objects[oi].end; ++i)
            if (!intersect(f.list.tris[i].bounds, tile).empty()) bins[oi].push_back(i);

    std::vector<int> vis(np);
    std::vector<float> depth(np), zmin(np, std::numeric_limits<float>::infinity());
    std::vector<Pixel> color(np);
    std::vector<float> acc(std::size_t(np) * 4, 0.f);
    std::vector<Fragment> frags;
    const bool visibility_only = f.pass == Pass::Shadow || f.pass == Pass::Depth;

    for (const auto& off : f.pattern) {
        const int ox = off[0], oy = off[1];
        std::fill(vis.begin(), vis.end(), -1);
        std::fill(depth.begin(), depth.end(), 1.f);
        std::fill(color.begin(), color.end(), Pixel{0, 0, 0, 0});
        auto index = [&](int px, int py) { return (py - tile.y0) * tw + (px - tile.x0); };
        auto sample_x = [&](int px) { return std::int64_t(px) * subpixel + ox; };
        auto sample_y = [&](int py) { return std::int64_t(py) * subpixel + oy; };

        // 1. The visibility buffer: the nearest opaque triangle at each sample.
        for (int oi : f.opaque) {
            const Object& o = *f.objects[std::size_t(oi)].obj;
            for (std::uint32_t ti : bins[std::size_t(oi)]) {
                const Triangle& t = f.list.tris[ti];
                if (!passes_cull(o.cull, t.front)) continue;
                scan(t, tile, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                    int k = index(px, py);
                    float z = depth_at(t, e0, e1, e2);
                    if (o.depth_test && !(z < depth[k])) return;  // GL_LESS
                    if (o.depth_write || visibility_only) depth[k] = z;
                    vis[k] = int(ti);
                });
            }
        }
        // Each visible sample is shaded once, whatever the overdraw was.
        for (int py = tile.y0; py < tile.y1; ++py)
            for (int px = tile.x0; px < tile.x1; ++px) {
                int k = index(px, py);
                if (vis[k] < 0) continue;
                const Triangle& t = f.list.tris[std::size_t(vis[k])];
                if (f.pass == Pass::Depth) {
                    float z;
                    interpolate(f.list, t, double(sample_x(px)), double(sample_y(py)), a_pos + 2, 1, &z);
                    zmin[k] = std::min(zmin[k], -z);  // eye distance along the view axis
                    color[k] = {1, 1, 1, 1};
                } else {
                    color[k] = shade(f, t, sample_x(px), sample_y(py));
                }
            }

        // 2. Transparent objects.
        std::uint32_t order = 0;
        frags.clear();
        for (const Item& item : f.transparent) {
            const Object& o = *f.objects[std::size_t(item.object)].obj;
            for (std::uint32_t ti : bins[std::size_t(item.object)]) {
                const Triangle& t = f.list.tris[ti];
                if (!passes_cull(item.cull, t.front)) continue;
                scan(t, tile, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                    int k = index(px, py);
                    float z = depth_at(t, e0, e1, e2);
                    if (o.depth_test && !(z < depth[k])) return;
                    Pixel c = shade(f, t, sample_x(px), sample_y(py));
                    if (f.oit) {
                        frags.push_back({k, z, order++, c});
                        return;
                    }
                    // Premultiplied over, glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA).
                    Pixel& dst = color[k];
                    float keep = 1.f - c[3];
                    for (int ch = 0; ch < 4; ++ch) dst[ch] = c[ch] + keep * dst[ch];
                    if (o.depth_write) depth[k] = z;
                });
            }
        }
        if (f.oit && !frags.empty()) {
            // Per sample: farthest first; equal depths in drawing order, as sorted drawing has them.
            std::sort(frags.begin(), frags.end(), [](const Fragment& x, const Fragment& y) {
                if (x.pixel != y.pixel) return x.pixel < y.pixel;
                if (x.z != y.z) return x.z > y.z;
                return x.order < y.order;
            });
            for (const Fragment& fr : frags) {
                Pixel& dst = color[fr.pixel];
                float keep = 1.f - fr.c[3];
                for (int ch = 0; ch < 4; ++ch) dst[ch] = fr.c[ch] + keep * dst[ch];
            }
        }
        // 3. Accumulate.
        for (int k = 0; k < np; ++k)
            for (int ch = 0; ch < 4; ++ch) acc[std::size_t(k) * 4 + ch] += color[k][ch];
    }

    // Resolve: the average of the sample passes, in premultiplied space.
    const float inv = 1.f / float(f.pattern.size());
    for (int py = 0; py < th; ++py) {
        float* dst = out_rgba + std::size_t(py) * out_stride;
        for (int px = 0; px < tw; ++px)
            for (int ch = 0; ch < 4; ++ch) dst[px * 4 + ch] = acc[(std::size_t(py) * tw + px) * 4 + ch] * inv;
        if (out_z)
            for (int px = 0; px < tw; ++px) out_z[std::size_t(py) * (out_stride / 4) + px] = zmin[std::size_t(py) * tw + px];
    }
}

std::vector<int> resolve_names(const std::vector<std::string>& wanted, const std::vector<std::string>& names,
                               const Scene& s, const char* what) {
    std::vector<int> r;
    for (const auto& w : wanted) {
        auto it = std::find(names.begin(), names.end(), w);
        if (it == names.end()) {
            std::string m = closest_match(w, names);
            throw Error(s.source + ": no " + what + " named '" + w + "'" + (m.empty() ? "" : " (did you mean '" + m + "'?)"));
        }
        r.push_back(int(it - names.begin()));
    }
    return r;
}

// The vertex stage of a request: the chosen objects and lights, and their clipped
// triangles, whose bounds are the render's data window. Shared by render() and
// render_extent(), so the two always agree.
void start_frame(Frame& f, const Scene& scene, const RenderRequest& request) {
    f.scene = &scene;
    f.pass = request.pass;
    f.vp = {scene.width, scene.height};
    int samples = request.samples > 0 ? request.samples : scene.samples;
    if (samples > max_samples)
        throw Error(scene.source + ": " + std::to_string(samples) + " samples; at most " + std::to_string(max_samples));
    f.pattern = sample_pattern(samples);

    // Which objects and lights.
    std::vector<bool> chosen(scene.objects.size(), request.objects.empty());
    for (int i : resolve_names(request.objects, object_names(scene), scene, "object")) chosen[std::size_t(i)] = true;
    f.measured.assign(scene.lights.size(), request.lights.empty());
    for (int i : resolve_names(request.lights, light_names(scene), scene, "light")) f.measured[std::size_t(i)] = true;

    // The vertex stage for the chosen objects.
    const bool lit_pass = f.pass == Pass::Color || f.pass == Pass::Shadow;
    f.list.n_attr = lit_pass ? a_direct + 3 * int(scene.lights.size()) : a_col + 4;
    reserve_vertex_stage(scene, chosen, f.list.n_attr);
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        if (!chosen[i]) continue;
        DrawObject d;
        int index = int(f.objects.size());
        f.objects.push_back(d);
        build_object(f, scene.objects[i], index, f.objects.back(), f.list);
    }
}

}  // namespace

comp::Box render_extent(const Scene& scene, const RenderRequest& request) {
    Frame f;
    start_frame(f, scene, request);
    return intersect(f.list.bounds, scene_display(scene));
}

comp::Image render(const Scene& scene, const RenderRequest& request) {
    Frame f;
    start_frame(f, scene, request);
    const bool lit_pass = f.pass == Pass::Color || f.pass == Pass::Shadow;

    comp::Box display = scene_display(scene);
    comp::Box data = intersect(f.list.bounds, display);
    reserve_frame(scene, data, f.pass == Pass::Depth, 0);
    comp::Image out(display, data, Init::Uninitialized, f.pass == Pass::Depth);
    if (data.empty()) return out;

    // More threads than the machine has gain nothing (and TBB fails on tens of thousands).
    tbb::task_arena arena(request.threads > 0 ? std::min(request.threads, tbb::info::default_concurrency())
                                              : tbb::task_arena::automatic);

    // Shadow maps, only where a pass will read them: the colour pass on shadow-receiving lit
    // objects, and the shadow pass for the measured lights.
    f.map_of_light.assign(scene.lights.size(), -1);
    bool receivers = false;
    std::size_t shadow_bytes = 0;
    for (const DrawObject& d : f.objects) receivers |= d.obj->lit && d.obj->receive_shadows;
    if (lit_pass && receivers)
        for (std::size_t i = 0; i < scene.lights.size(); ++i) {
            const Light& l = scene.lights[i];
            if (!l.shadow.enabled || (f.pass == Pass::Shadow && !f.measured[i])) continue;
            shadow_bytes += shadow_map_bytes(scene, l);
            reserve_frame(scene, data, f.pass == Pass::Depth, shadow_bytes);
            f.map_of_light[i] = int(f.maps.size());
            f.maps.push_back(build_light_shadow(scene, l, arena));
        }

    // Drawing order.
    std::vector<int> blended;
    for (std::size_t i = 0; i < f.objects.size(); ++i) {
        const Object& o = *f.objects[i].obj;
        bool blend = o.transparent && (f.pass == Pass::Color || f.pass == Pass::Matte);
        (blend ? blended : f.opaque).push_back(int(i));
    }
    f.oit = scene.transparency == Transparency::OrderIndependent;
    if (!f.oit)
        // Back to front by the eye depth of each object's centre; ties keep scene order.
        std::stable_sort(blended.begin(), blended.end(),
                         [&](int a, int b) { return f.objects[std::size_t(a)].sort_z < f.objects[std::size_t(b)].sort_z; });
    for (int i : blended) {
        const Object& o = *f.objects[std::size_t(i)].obj;
        if (!f.oit && o.closed && o.cull == Cull::None) {
            f.transparent.push_back({i, Cull::Front});  // its far faces first...
            f.transparent.push_back({i, Cull::Back});   // ...then its near faces over them
        } else {
            f.transparent.push_back({i, o.cull});
        }
    }

    // The fragment stage, tile by tile.
    int tiles_x = (data.width() + tile_size - 1) / tile_size, tiles_y = (data.height() + tile_size - 1) / tile_size;
    arena.execute([&] {
        tbb::parallel_for(0, tiles_x * tiles_y, [&](int ti) {
            int tx = ti % tiles_x, ty = ti / tiles_x;
            Box tile{data.x0 + tx * tile_size, data.y0 + ty * tile_size, std::min(data.x1, data.x0 + (tx + 1) * tile_size),
                     std::min(data.y1, data.y0 + (ty + 1) * tile_size)};
            float* z = out.has_depth() ? out.depth_row(tile.y0) + (tile.x0 - data.x0) : nullptr;
            render_tile(f, tile, out.pixel(tile.x0, tile.y0), data.width() * 4, z);
        });
    });
    return out;
}

}  // namespace comp::raster

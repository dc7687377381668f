// comp::raster — rendering a scene: the vertex stage, then the tiled fragment stage with its
// passes, transparency and supersampling (shadow maps come from shadow.cpp when needed).
//
// plan() runs the vertex stage once and keeps its product (a Frame: the chosen objects and
// their clipped triangles, whose bounds are the data window); RenderPlan::draw() adds what
// only drawing needs (a Drawing: shadow maps and drawing order) and runs the fragment stage.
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
// In the colour pass, the fragments of Phong-lit and unlit objects are shaded eight of one
// triangle at a time (shade_batch, lanes.h), with the bits they would have one at a time.
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "comp/error.h"
#include "comp/limits.h"
#include "comp/raster/render.h"
#include "comp/suggest.h"
#include "raster/fragment_ops.h"
#include "raster/lanes.h"
#include "raster/raster.h"
#include "raster/render_budget.h"
#include "raster/scene.h"
#include "raster/shade.h"
#include "raster/shadow.h"
#include "raster/texture.h"

// The batches' vector types (lanes.h) live only inside inlined code; GCC reports their ABI
// note at the end of the file, so it is silenced for the whole file.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace comp::raster {

std::optional<Pass> find_pass(std::string_view name) {
    if (name == "color") return Pass::Color;
    if (name == "shadow") return Pass::Shadow;
    if (name == "matte") return Pass::Matte;
    if (name == "depth") return Pass::Depth;
    if (name == "deep") return Pass::Deep;
    return std::nullopt;
}

std::string_view pass_name(Pass pass) {
    switch (pass) {
        case Pass::Color: return "color";
        case Pass::Shadow: return "shadow";
        case Pass::Matte: return "matte";
        case Pass::Depth: return "depth";
        case Pass::Deep: return "deep";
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

// The vertex stage's product, which a RenderPlan keeps: the chosen objects and lights and
// their clipped triangles.
struct Frame {
    const Scene* scene = nullptr;
    Pass pass = Pass::Color;
    int threads = 0;                  // 0 = all
    Viewport vp;
    std::vector<DrawObject> objects;  // the chosen objects, scene order
    TriangleList list;
    std::vector<bool> measured;       // shadow pass: lights whose loss is measured
    std::vector<std::array<int, 2>> pattern;
};

// What one draw adds to a frame: the shadow maps its pass reads, and the drawing order.
struct Drawing {
    Drawing(const Frame& f, const Box& e) : frame(f), extent(e), held(e) {}
    const Frame& frame;
    Box extent;                       // the data window drawn (the plan's extent)
    Box held;                         // the pixels held at once, reckoned with the shadow maps (none for bands)
    std::vector<LightShadow> maps;
    std::vector<int> map_of_light;    // index into maps per scene light, -1 without a map
    std::vector<int> opaque;          // visibility-buffer objects, in scene order
    std::vector<Item> transparent;    // blended objects in drawing order
    bool oit = false;
    int tiles_at_once = 1;            // tiles drawn in parallel (each keeps its own fragments)
    // Some chosen object sets GL's per-fragment state: the colour pass draws every object in
    // file order through it (fragment_ops.h), each with its state or the default one.
    bool gl_order = false;
    std::vector<Item> in_order;
    std::vector<FragmentState> states;  // per frame object
    std::vector<LitTerms> terms;        // per frame object: its material's light products (lit passes)
    std::vector<char> batched;          // per frame object: shaded eight fragments at a time (shade_batch)
};

// The colour, deep and shadow passes light their fragments; matte and depth do not.
bool lit_pass(Pass p) { return p == Pass::Color || p == Pass::Deep || p == Pass::Shadow; }

bool passes_cull(Cull c, bool front) { return c == Cull::None || (c == Cull::Back ? front : !front); }

Mat4 normal_matrix(const Mat4& mv) { return transpose(inverse(mv)); }

// Gouraud and flat objects are lit per vertex in the colour pass; the lighting then travels
// as attributes (a_amb, a_direct) and only Phong objects are lit per fragment.
bool lit_per_vertex(const Frame& f, const Object& o) {
    return (f.pass == Pass::Color || f.pass == Pass::Deep) && o.lit && o.shading != Shading::Phong;
}

// A wide line: a rectangle `width` pixels across, built in clip space (ortho: w = 1).
void build_line2d(const Frame& f, const Object& o, const Mat4& mv, int index, TriangleList& list) {
    const Mat4& proj = f.scene->camera.projection;
    Vec4 c0 = proj * (mv * Vec4(o.line_from, 1.f)), c1 = proj * (mv * Vec4(o.line_to, 1.f));
    float dx = (c1.x - c0.x) * 0.5f * float(f.vp.width), dy = (c1.y - c0.y) * 0.5f * float(f.vp.height);
    float len = std::hypot(dx, dy);
    if (len == 0) return;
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
}

// A mesh: eye-space attributes (and Gouraud/flat lighting) per vertex, then clip
// coordinates, assembled into triangles and clipped.
void build_mesh(const Frame& f, const Object& o, const Mat4& mv, int index, TriangleList& list) {
    const Scene& s = *f.scene;
    const Mat4& proj = s.camera.projection;
    Mat4 nm = normal_matrix(mv);
    const int nl = int(s.lights.size());
    const bool vertex_light = lit_per_vertex(f, o);
    const Mesh& m = *o.mesh;
    const LitTerms terms = vertex_light ? lit_terms(s, o.material) : LitTerms{};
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
            Lighting l = light_fragment(s, terms, p, n);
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
}

// Vertex stage for the camera: one object's triangles, appended to the frame's list.
void build_object(const Frame& f, const Object& o, int index, DrawObject& d, TriangleList& list) {
    Mat4 mv = f.scene->camera.view * o.model;
    d.obj = &o;
    d.begin = std::uint32_t(list.tris.size());
    Vec3 lo, hi;
    object_bounds(o, lo, hi);
    d.sort_z = mv.point((lo + hi) * 0.5f).z;
    if (o.is_line2d) build_line2d(f, o, mv, index, list);
    else build_mesh(f, o, mv, index, list);
    d.end = std::uint32_t(list.tris.size());
}

// ---- Fragment shading ---------------------------------------------------------------------

float opacity(const Object& o, const float* a) {
    float va = a[a_col + 3];
    return o.lit ? o.alpha : o.color.w * o.alpha * va;
}

// The shadow pass: alpha = 1 - lit / unshadowed luminance of the lighting, where "lit" loses
// only the measured lights' shadowed direct light: then plate * (1 - alpha), i.e. `shadow
// over plate`, has the luminance of the shadowed picture wherever the plate is the
// unshadowed one.
Pixel shade_shadow(const Drawing& d, const Object& o, const LitTerms& terms, const float* a, Vec3 p) {
    const Frame& f = d.frame;
    const Scene& s = *f.scene;
    if (!o.lit || !o.receive_shadows) return {0, 0, 0, 0};
    Vec3 n = normalize({a[a_nrm], a[a_nrm + 1], a[a_nrm + 2]});
    Lighting l = light_fragment(s, terms, p, n);
    Vec3 unshadowed = l.ambient, lost{0.f}, shadowing{0.f};
    for (std::size_t i = 0; i < s.lights.size(); ++i) {
        unshadowed += l.direct[i];
        if (f.measured[i] && d.map_of_light[i] >= 0) {
            lost += (1.f - d.maps[std::size_t(d.map_of_light[i])].visibility(p)) * l.direct[i];
            shadowing += l.direct[i];
        }
    }
    // Coverage: the share of the measured lights' direct light that is blocked, as a shadow
    // catcher writes it; luminance: the share of all the light there that is lost.
    float total = luminance(s.shadow_matte == ShadowMatte::Coverage ? shadowing : unshadowed);
    return {0, 0, 0, total > 0 ? luminance(lost) / total : 0.f};
}

// Gouraud and flat objects: the lighting interpolated from the vertices.
Lighting interpolated_lighting(const Scene& s, const float* a) {
    Lighting l;
    l.ambient = {a[a_amb], a[a_amb + 1], a[a_amb + 2]};
    for (std::size_t i = 0; i < s.lights.size(); ++i)
        l.direct[i] = {a[a_direct + 3 * i], a[a_direct + 3 * i + 1], a[a_direct + 3 * i + 2]};
    return l;
}

// Light's shadow at one fragment, or at eight.
// (Inlined, as the vector types need: lanes.h.)
[[gnu::always_inline]] inline float lane_visibility(const LightShadow& shadow, const V3<float>& p) {
    return shadow.visibility({p.x, p.y, p.z});
}
[[gnu::always_inline]] inline F8 lane_visibility(const LightShadow& shadow, const V3<F8>& p) {
    F8 v;
    for (int j = 0; j < lanes; ++j) v[j] = shadow.visibility({p.x[j], p.y[j], p.z[j]});
    return v;
}

// The colour pass's straight colour and alpha before texturing, for one fragment or eight:
// a lit object's lighting (lit here, Phong, or interpolated from the vertices, Gouraud and
// flat) with each light's direct part dimmed by its shadow, then GL's clamp when asked;
// an unlit one's colour times the vertex colour (vcol, va).
template <class F>
[[gnu::always_inline]] inline void base_color(const Drawing& d, const Object& o, const LightingLanes<F>& l,
                                              const V3<F>& p, const V3<F>& vcol, F va, V3<F>& c, F& al) {
    if (!o.lit) {
        c = broadcast3<F>(o.color.xyz()) * vcol;
        al = broadcast<F>(o.color.w * o.alpha) * va;  // opacity()
        return;
    }
    c = l.ambient;
    for (std::size_t i = 0; i < d.frame.scene->lights.size(); ++i) {
        F vis = broadcast<F>(1.f);
        if (o.receive_shadows && d.map_of_light[i] >= 0)
            vis = lane_visibility(d.maps[std::size_t(d.map_of_light[i])], p);
        c = c + vis * l.direct[i];
    }
    if (o.clamp_color) c = clamp01(c);  // GL clamps the lit colour before texturing
    al = broadcast<F>(o.alpha);
}

// The premultiplied fragment colour out (r, g, b, a) after fog, in premultiplied form, and
// GL's colour clamp when asked, for one fragment or eight.
template <class F>
[[gnu::always_inline]] inline void fog_and_clamp(const Scene& s, const Object& o, const V3<F>& p, F* out) {
    if (s.fog.mode != FogMode::None) {
        // f * C + (1 - f) * C_fog, both weighted by alpha.
        F ff = fog_factor(s.fog, length(p));
        for (int k = 0; k < 3; ++k) out[k] = ff * out[k] + (broadcast<F>(1.f) - ff) * broadcast<F>(s.fog.color[k]) * out[3];
    }
    // GL's fragment colour clamp, in premultiplied form: the straight colour within [0, 1].
    if (o.clamp_color)
        for (int k = 0; k < 3; ++k) out[k] = select(out[k] < F{}, F{}, select(out[3] < out[k], out[3], out[k]));
}

// A sample: the edge functions' values there (which scan() gives), from which every
// attribute is interpolated.
struct Sample {
    std::int64_t e[3];
};

Sample sample_at(const Triangle& t, std::int64_t sx, std::int64_t sy) {
    Sample s;
    edge_values(t, sx, sy, s.e);
    return s;
}

// The filtered texel at sample s, where the texture coordinates are uv (the fragment's own,
// already interpolated there).
Vec4 texel(const Frame& f, const Triangle& t, const Texture& texture, const float* uv, const Sample& s) {
    // Screen-space derivatives of s,t: the same rational interpolant one pixel over (an edge
    // function grows by a * 256 one pixel right, b * 256 one pixel down).
    float ux[2], uy[2];
    std::int64_t ex[3], ey[3];
    for (int i = 0; i < 3; ++i) ex[i] = s.e[i] + t.edge[i].a * subpixel, ey[i] = s.e[i] + t.edge[i].b * subpixel;
    interpolate_edges(f.list, t, ex, {a_uv, 2}, ux);
    interpolate_edges(f.list, t, ey, {a_uv, 2}, uy);
    TexDerivs dv{ux[0] - uv[0], ux[1] - uv[1], uy[0] - uv[0], uy[1] - uv[1]};
    return sample_texture(texture, uv[0], uv[1], dv);
}

// GL's fragment colour, straight: fog on the colour itself, then GL's clamp when asked.
Pixel straight_fragment(const Scene& s, const Object& o, Vec3 c, float al, Vec3 p) {
    if (s.fog.mode != FogMode::None) {
        float ff = fog_factor(s.fog, length(p));
        c = ff * c + (1.f - ff) * s.fog.color;
    }
    if (o.clamp_color) c = clamp01(c);
    return {c.x, c.y, c.z, al};
}

// The colour pass from a fragment's attributes, its lighting (lit objects) and its filtered
// texel (textured ones): the lit or unlit colour, then the texture, then fog; premultiplied,
// or (straight) the straight colour a GL program's fragment has, for GL's blend factors.
Pixel color_fragment(const Drawing& d, const Object& o, const float* a, const Lighting& l, Vec4 tex, bool straight) {
    const Scene& s = *d.frame.scene;
    const V3<float> p{a[a_pos], a[a_pos + 1], a[a_pos + 2]};
    Pixel out;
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
        LightingLanes<float> ll;
        ll.ambient = {l.ambient.x, l.ambient.y, l.ambient.z};
        for (std::size_t i = 0; i < s.lights.size(); ++i) ll.direct[i] = {l.direct[i].x, l.direct[i].y, l.direct[i].z};
        V3<float> c;
        float al;
        base_color<float>(d, o, ll, p, {a[a_col], a[a_col + 1], a[a_col + 2]}, a[a_col + 3], c, al);
        if (o.texture) texture_env<float>(o.texture->env, o.texture->env_color, c, al, {tex.x, tex.y, tex.z}, tex.w);
        if (straight) return straight_fragment(s, o, {c.x, c.y, c.z}, al, {p.x, p.y, p.z});
        out = {c.x * al, c.y * al, c.z * al, al};  // the fragment output (alpha * rgb, alpha)
    }
    fog_and_clamp<float>(s, o, p, out.data());
    return out;
}

// The colour pass at one sample (straight: see color_fragment).
Pixel shade_color(const Drawing& d, const Triangle& t, const float* a, const Sample& sample, bool straight = false) {
    const Frame& f = d.frame;
    const Object& o = *f.objects[std::size_t(t.object)].obj;
    Lighting l;
    if (o.lit && o.shading == Shading::Phong)
        l = light_fragment(*f.scene, d.terms[std::size_t(t.object)], {a[a_pos], a[a_pos + 1], a[a_pos + 2]},
                           normalize({a[a_nrm], a[a_nrm + 1], a[a_nrm + 2]}));
    else if (o.lit)
        l = interpolated_lighting(*f.scene, a);
    Vec4 tex = o.texture ? texel(f, t, *o.texture, a + a_uv, sample) : Vec4{1, 1, 1, 1};
    return color_fragment(d, o, a, l, tex, straight);
}

// The fragment of triangle t at a sample, in the frame's pass (straight: see shade_color).
COMP_RASTER_HOT Pixel shade(const Drawing& d, const Triangle& t, const Sample& sample, bool straight = false) {
    const Frame& f = d.frame;
    const Object& o = *f.objects[std::size_t(t.object)].obj;
    // Only the attributes this fragment reads: per-vertex lighting exists only for Gouraud
    // and flat objects in the colour pass.
    float a[max_attrs];
    int n = lit_per_vertex(f, o) ? f.list.n_attr : std::min(f.list.n_attr, int(a_amb));
    interpolate_edges(f.list, t, sample.e, {0, n}, a);
    if (f.pass == Pass::Matte) {
        float al = opacity(o, a);
        return {al, al, al, al};
    }
    if (f.pass == Pass::Shadow)
        return shade_shadow(d, o, d.terms[std::size_t(t.object)], a, {a[a_pos], a[a_pos + 1], a[a_pos + 2]});
    return shade_color(d, t, a, sample, straight);
}

// ---- Batches: up to eight fragments of one triangle shaded at once -------------------------
// The colour pass of objects lit per fragment (Phong) or unlit interpolates, lights,
// textures and fogs their fragments eight at a time (lanes.h: each lane the scalar
// arithmetic, so the same bits as shade()); only shadow-map lookups go lane by lane.

struct Batch {
    int n = 0;
    double e[3][lanes];  // each lane's edge values (exact integers); lanes from n on repeat lane 0's
    int pixel[lanes];
    float z[lanes];
};

// Whether shade_batch() can take an object's fragments.
bool batchable(const Frame& f, const Object& o) {
    return f.pass == Pass::Color && !o.premultiplied && (!o.lit || o.shading == Shading::Phong);
}

void add_lane(Batch& b, int pixel, float z, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
    b.pixel[b.n] = pixel, b.z[b.n] = z;
    b.e[0][b.n] = double(e0), b.e[1][b.n] = double(e1), b.e[2][b.n] = double(e2);
    ++b.n;
}

// The batch's attribute k, eight lanes.
[[gnu::always_inline]] inline V3<F8> load3(const float (*a)[lanes], int k) {
    return {load8(a[k]), load8(a[k + 1]), load8(a[k + 2])};
}

// The texture coordinates one pixel right and one down of each lane (texel()'s derivatives).
[[gnu::always_inline]] inline void texture_neighbours(const Frame& f, const Triangle& t, const Batch& b,
                                                      float (*ux)[lanes], float (*uy)[lanes]) {
    // Integers far below 2^53: these sums are exact, as the scan's integer steps are.
    double ex[3][lanes], ey[3][lanes];
    for (int i = 0; i < 3; ++i) {
        const double dx = double(t.edge[i].a * subpixel), dy = double(t.edge[i].b * subpixel);
        for (int j = 0; j < lanes; ++j) ex[i][j] = b.e[i][j] + dx, ey[i][j] = b.e[i][j] + dy;
    }
    interpolate_batch(f.list, t, ex, {a_uv, 2}, ux);
    interpolate_batch(f.list, t, ey, {a_uv, 2}, uy);
}

// The batch's texels, eight lanes (rgb, alpha).
[[gnu::always_inline]] inline void sample_batch(const Frame& f, const Triangle& t, const Texture& texture,
                                                const Batch& b, const float (*a)[lanes], V3<F8>& tc, F8& ta) {
    float ux[2][lanes], uy[2][lanes];
    texture_neighbours(f, t, b, ux, uy);
    const F8 u = load8(a[a_uv]), v = load8(a[a_uv + 1]);
    const F8 deriv[4] = {load8(ux[0]) - u, load8(ux[1]) - v, load8(uy[0]) - u, load8(uy[1]) - v};
    float d8[4][lanes], rgba[4][lanes];
    std::memcpy(d8, deriv, sizeof d8);
    sample_texture_batch(texture, a[a_uv], a[a_uv + 1], d8, b.n, rgba);
    tc = {load8(rgba[0]), load8(rgba[1]), load8(rgba[2])};
    ta = load8(rgba[3]);
}

// shade() of each of the batch's lanes, into out[0 .. b.n - 1]: color_fragment's steps,
// eight lanes at a time.
COMP_RASTER_HOT void shade_batch(const Drawing& d, const Triangle& t, Batch& b, Pixel* out) {
    const Frame& f = d.frame;
    const Scene& s = *f.scene;
    const Object& o = *f.objects[std::size_t(t.object)].obj;
    for (int i = 0; i < 3; ++i)
        for (int j = b.n; j < lanes; ++j) b.e[i][j] = b.e[i][0];
    float a[a_amb][lanes];
    // A lit object reads no vertex colour (its colour is the lighting's).
    interpolate_batch(f.list, t, b.e, {0, o.lit ? int(a_col) : int(a_amb)}, a);
    const V3<F8> p = load3(a, a_pos);
    LightingLanes<F8> light;
    if (o.lit) light_lanes<F8>(s, d.terms[std::size_t(t.object)], p, normalize(load3(a, a_nrm)), light);
    V3<F8> c;
    F8 al;
    if (o.lit) base_color<F8>(d, o, light, p, V3<F8>{}, F8{}, c, al);
    else base_color<F8>(d, o, light, p, load3(a, a_col), load8(a[a_col + 3]), c, al);
    if (o.texture) {
        V3<F8> tc;
        F8 ta;
        sample_batch(f, t, *o.texture, b, a, tc, ta);
        texture_env<F8>(o.texture->env, o.texture->env_color, c, al, tc, ta);
    }
    F8 rgba[4] = {c.x * al, c.y * al, c.z * al, al};  // the fragment output (alpha * rgb, alpha)
    fog_and_clamp<F8>(s, o, p, rgba);
    for (int j = 0; j < b.n; ++j) out[j] = {rgba[0][j], rgba[1][j], rgba[2][j], rgba[3][j]};
}

// ---- The tile loop ------------------------------------------------------------------------

struct Fragment {
    int pixel;
    float z;
    std::uint32_t order;  // drawing order, which breaks depth ties as sorted drawing does
    Pixel c;
};

// One tile's buffers, reused by each of its sample passes; index() numbers its pixels.
struct Tile {
    Tile(const Frame& f, const Box& b);
    int index(int px, int py) const { return (py - box.y0) * width + (px - box.x0); }

    Box box;
    int width, pixels;
    std::vector<std::vector<std::uint32_t>> bins;  // per object: its triangles whose bounds meet the tile
    std::vector<int> vis;         // the visibility buffer: the nearest opaque triangle, -1 for none
    std::vector<float> depth;     // window depth of this sample pass
    std::vector<float> zmin;      // depth pass: the nearest eye distance over all samples
    std::vector<Pixel> color;     // this sample pass's colour
    std::vector<float> acc;       // 4 floats per pixel: the sum over samples (several samples only)
    std::vector<Fragment> frags;  // order-independent transparency: this pass's fragments
    std::vector<std::uint8_t> stencil;  // GL order only: the 8-bit stencil buffer, cleared to 0
};

Tile::Tile(const Frame& f, const Box& b)
    : box(b), width(b.width()), pixels(b.width() * b.height()), bins(f.objects.size()), vis(pixels), depth(pixels),
      zmin(pixels, std::numeric_limits<float>::infinity()), color(pixels),
      acc(f.pattern.size() > 1 ? std::size_t(pixels) * 4 : 0, 0.f) {
    // Bin the triangles once: only those whose bounds meet the tile, per object.
    for (std::size_t oi = 0; oi < f.objects.size(); ++oi)
        for (std::uint32_t i = f.objects[oi].begin; i < f.objects[oi].end; ++i)
            if (!intersect(f.list.tris[i].bounds, box).empty()) bins[oi].push_back(i);
}

std::int64_t grid(int pixel, int offset) { return std::int64_t(pixel) * subpixel + offset; }

// 1. The visibility buffer: the nearest opaque triangle at each sample.
void draw_opaque(const Drawing& d, Tile& tile, int ox, int oy) {
    const Frame& f = d.frame;
    const bool visibility_only = f.pass == Pass::Shadow || f.pass == Pass::Depth;
    for (int oi : d.opaque) {
        const Object& o = *f.objects[std::size_t(oi)].obj;
        for (std::uint32_t ti : tile.bins[std::size_t(oi)]) {
            const Triangle& t = f.list.tris[ti];
            if (!passes_cull(o.cull, t.front)) continue;
            scan(t, tile.box, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                int k = tile.index(px, py);
                float z = depth_at(t, e0, e1, e2);
                if (o.depth_test && !(z < tile.depth[k])) return;  // GL_LESS
                if (o.depth_write || visibility_only) tile.depth[k] = z;
                tile.vis[k] = int(ti);
            });
        }
    }
}

// The batch's fragments shaded into the tile's colour; the batch is emptied.
void flush_visible(const Drawing& d, Tile& tile, Batch& b, int tri) {
    if (b.n == 0) return;
    Pixel c[lanes];
    shade_batch(d, d.frame.list.tris[std::size_t(tri)], b, c);
    for (int j = 0; j < b.n; ++j) tile.color[b.pixel[j]] = c[j];
    b.n = 0;
}

// Each visible sample is shaded once, whatever the overdraw was; those of a batched object
// eight of one triangle at a time.
void shade_visible(const Drawing& d, Tile& tile, int ox, int oy) {
    const Frame& f = d.frame;
    Batch batch;
    int batch_tri = -1;
    for (int py = tile.box.y0; py < tile.box.y1; ++py)
        for (int px = tile.box.x0; px < tile.box.x1; ++px) {
            int k = tile.index(px, py);
            if (tile.vis[k] < 0) continue;
            const Triangle& t = f.list.tris[std::size_t(tile.vis[k])];
            Sample sample = sample_at(t, grid(px, ox), grid(py, oy));
            if (f.pass == Pass::Depth) {
                float z;
                interpolate_edges(f.list, t, sample.e, {a_pos + 2, 1}, &z);
                tile.zmin[k] = std::min(tile.zmin[k], -z);  // eye distance along the view axis
                tile.color[k] = {1, 1, 1, 1};
            } else if (d.batched[std::size_t(t.object)]) {
                if (tile.vis[k] != batch_tri) flush_visible(d, tile, batch, batch_tri);
                batch_tri = tile.vis[k];
                add_lane(batch, k, 0.f, sample.e[0], sample.e[1], sample.e[2]);
                if (batch.n == lanes) flush_visible(d, tile, batch, batch_tri);
            } else {
                tile.color[k] = shade(d, t, sample);
            }
        }
    flush_visible(d, tile, batch, batch_tri);
}

// Premultiplied over, glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA).
void blend_over(Pixel& dst, const Pixel& c) {
    float keep = 1.f - c[3];
    for (int ch = 0; ch < 4; ++ch) dst[ch] = c[ch] + keep * dst[ch];
}

// A transparent fragment that passed the depth test: kept (order-independent) or blended.
void transparent_fragment(const Drawing& d, const Object& o, Tile& tile, int k, float z, const Pixel& c,
                          std::uint32_t& order) {
    if (d.oit) {
        if (tile.frags.size() == tile.frags.capacity())
            reserve_fragments(*d.frame.scene, std::max<std::size_t>(64, 2 * tile.frags.size()), sizeof(Fragment),
                              d.tiles_at_once);
        tile.frags.push_back({k, z, order++, c});
        return;
    }
    blend_over(tile.color[k], c);
    if (o.depth_write) tile.depth[k] = z;
}

// 2. Transparent objects, blended as they come or, order-independent, kept as fragments.
// A triangle covers each sample once, so its fragments may be shaded in batches before
// they are blended: none of them reads what another writes.
void draw_transparent(const Drawing& d, Tile& tile, int ox, int oy) {
    const Frame& f = d.frame;
    std::uint32_t order = 0;
    tile.frags.clear();
    Batch b;
    Pixel c[lanes];
    for (const Item& item : d.transparent) {
        const Object& o = *f.objects[std::size_t(item.object)].obj;
        const bool batched = d.batched[std::size_t(item.object)];
        for (std::uint32_t ti : tile.bins[std::size_t(item.object)]) {
            const Triangle& t = f.list.tris[ti];
            if (!passes_cull(item.cull, t.front)) continue;
            auto flush = [&] {
                if (b.n == 0) return;
                shade_batch(d, t, b, c);
                for (int j = 0; j < b.n; ++j) transparent_fragment(d, o, tile, b.pixel[j], b.z[j], c[j], order);
                b.n = 0;
            };
            scan(t, tile.box, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                int k = tile.index(px, py);
                float z = depth_at(t, e0, e1, e2);
                if (o.depth_test && !(z < tile.depth[k])) return;
                if (!batched) return transparent_fragment(d, o, tile, k, z, shade(d, t, {{e0, e1, e2}}), order);
                add_lane(b, k, z, e0, e1, e2);
                if (b.n == lanes) flush();
            });
            flush();
        }
    }
}

// Order-independent transparency: per sample, farthest first; equal depths in drawing
// order, as sorted drawing has them.
void composite_fragments(Tile& tile) {
    std::sort(tile.frags.begin(), tile.frags.end(), [](const Fragment& x, const Fragment& y) {
        if (x.pixel != y.pixel) return x.pixel < y.pixel;
        if (x.z != y.z) return x.z > y.z;
        return x.order < y.order;
    });
    for (const Fragment& fr : tile.frags) blend_over(tile.color[fr.pixel], fr.c);
}

// A scene with GL's per-fragment state: every object in file order, each fragment shaded,
// then scissor, alpha test, stencil and depth tests, blending (fragment_ops.h), as GL draws.
void draw_in_gl_order(const Drawing& d, Tile& tile, int ox, int oy) {
    const Frame& f = d.frame;
    for (const Item& item : d.in_order) {
        const FragmentState& st = d.states[std::size_t(item.object)];
        Box box = st.scissor ? intersect(tile.box, st.scissor_box) : tile.box;
        for (std::uint32_t ti : tile.bins[std::size_t(item.object)]) {
            const Triangle& t = f.list.tris[ti];
            if (!passes_cull(item.cull, t.front)) continue;
            scan(t, box, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                int k = tile.index(px, py);
                Pixel c = shade(d, t, {{e0, e1, e2}}, st.straight_source);
                if (!compare(st.alpha_func, c[3], st.alpha_ref)) return;
                if (!stencil_and_depth(st, depth_at(t, e0, e1, e2), tile.depth[k], tile.stencil[std::size_t(k)])) return;
                // The colour buffer holds what GL's would: without blending, the fragment as it is.
                tile.color[k] = st.blend ? blend(st.blending, c, tile.color[k]) : c;
            });
        }
    }
}

// One tile of the result: all its sample passes, then their average into out_rgba (and the
// nearest depth into out_z for the depth pass).
COMP_RASTER_HOT void render_tile(const Drawing& d, const Box& box, float* out_rgba, int out_stride, float* out_z) {
    const Frame& f = d.frame;
    Tile tile(f, box);
    for (const auto& off : f.pattern) {
        const int ox = off[0], oy = off[1];
        std::fill(tile.vis.begin(), tile.vis.end(), -1);
        std::fill(tile.depth.begin(), tile.depth.end(), 1.f);
        std::fill(tile.color.begin(), tile.color.end(), Pixel{0, 0, 0, 0});
        if (d.gl_order) {
            tile.stencil.assign(std::size_t(tile.pixels), 0);
            draw_in_gl_order(d, tile, ox, oy);
        } else {
            draw_opaque(d, tile, ox, oy);
            shade_visible(d, tile, ox, oy);
            draw_transparent(d, tile, ox, oy);
            if (d.oit && !tile.frags.empty()) composite_fragments(tile);
        }
        // 3. Accumulate (one sample: its colour is the result).
        if (!tile.acc.empty())
            for (int k = 0; k < tile.pixels; ++k)
                for (int ch = 0; ch < 4; ++ch) tile.acc[std::size_t(k) * 4 + ch] += tile.color[k][ch];
    }

    // Resolve: the average of the sample passes, in premultiplied space. One sample is
    // written as the sum and average would make it: 0 + c (which turns -0 into +0), times 1.
    const int tw = box.width(), th = box.height();
    const float inv = 1.f / float(f.pattern.size());
    for (int py = 0; py < th; ++py) {
        float* dst = out_rgba + std::size_t(py) * out_stride;
        if (tile.acc.empty())
            for (int px = 0; px < tw; ++px)
                for (int ch = 0; ch < 4; ++ch) dst[px * 4 + ch] = 0.f + tile.color[std::size_t(py) * tw + px][ch];
        else
            for (int px = 0; px < tw; ++px)
                for (int ch = 0; ch < 4; ++ch) dst[px * 4 + ch] = tile.acc[(std::size_t(py) * tw + px) * 4 + ch] * inv;
        if (out_z)
            for (int px = 0; px < tw; ++px)
                out_z[std::size_t(py) * (out_stride / 4) + px] = tile.zmin[std::size_t(py) * tw + px];
    }
}

// ---- The deep pass ------------------------------------------------------------------------
// Every fragment of every chosen object, none hiding another. In each sample pass an object's
// fragments at a sample are numbered by depth (its layers: a closed object's near and far
// faces); layer k of object o at a pixel gathers o's k-th fragment of every sample pass, so
// a layer covering the whole pixel is one sample of the object's alpha, and one covering a
// part of it (an edge) has that share as alpha.

struct DeepFragment {
    int pixel, object;
    float eye;  // eye distance along the view axis
    Pixel c;
};

struct LayerPart {  // one sample pass's fragment of a layer
    int pixel, object, layer;
    float eye;
    Pixel c;
};

void collect_deep_fragments(const Drawing& d, Tile& tile, int ox, int oy, std::vector<DeepFragment>& frags) {
    const Frame& f = d.frame;
    frags.clear();
    for (std::size_t oi = 0; oi < f.objects.size(); ++oi) {
        const Object& o = *f.objects[oi].obj;
        for (std::uint32_t ti : tile.bins[oi]) {
            const Triangle& t = f.list.tris[ti];
            if (!passes_cull(o.cull, t.front)) continue;
            scan(t, tile.box, ox, oy, [&](int px, int py, std::int64_t e0, std::int64_t e1, std::int64_t e2) {
                const std::int64_t e[3] = {e0, e1, e2};
                float z;
                interpolate_edges(f.list, t, e, {a_pos + 2, 1}, &z);
                if (frags.size() == frags.capacity())
                    reserve_fragments(*f.scene, std::max<std::size_t>(64, 2 * frags.size()), sizeof(DeepFragment),
                                      d.tiles_at_once);
                frags.push_back({tile.index(px, py), int(oi), -z, shade(d, t, {{e0, e1, e2}})});
            });
        }
    }
}

// One tile of the deep pass: its samples with their pixels (tile-relative), by pixel.
std::vector<std::pair<int, DeepSample>> deep_tile(const Drawing& d, const Box& box) {
    const Frame& f = d.frame;
    Tile tile(f, box);
    std::vector<DeepFragment> frags;
    std::vector<LayerPart> parts;
    auto by_pixel_object = [](const auto& x, const auto& y) {
        return x.pixel != y.pixel ? x.pixel < y.pixel : x.object < y.object;
    };
    for (const auto& off : f.pattern) {
        collect_deep_fragments(d, tile, off[0], off[1], frags);
        std::sort(frags.begin(), frags.end(), [&](const DeepFragment& x, const DeepFragment& y) {
            if (x.pixel != y.pixel || x.object != y.object) return by_pixel_object(x, y);
            return x.eye < y.eye;
        });
        for (std::size_t i = 0; i < frags.size(); ++i) {
            const bool same = i > 0 && frags[i].pixel == frags[i - 1].pixel && frags[i].object == frags[i - 1].object;
            const int layer = same ? parts.back().layer + 1 : 0;
            parts.push_back({frags[i].pixel, frags[i].object, layer, frags[i].eye, frags[i].c});
        }
    }
    std::sort(parts.begin(), parts.end(), [&](const LayerPart& x, const LayerPart& y) {
        if (x.pixel != y.pixel || x.object != y.object) return by_pixel_object(x, y);
        return x.layer < y.layer;
    });
    // Each layer: the sum of its parts over the sample passes, divided by their number (in
    // double, as the colour pass's average), at the parts' mean eye distance.
    std::vector<std::pair<int, DeepSample>> out;
    const double inv = 1.0 / double(f.pattern.size());
    for (std::size_t i = 0; i < parts.size();) {
        std::size_t j = i;
        double sum[4] = {0, 0, 0, 0}, eye = 0;
        for (; j < parts.size() && parts[j].pixel == parts[i].pixel && parts[j].object == parts[i].object &&
               parts[j].layer == parts[i].layer;
             ++j) {
            for (int ch = 0; ch < 4; ++ch) sum[ch] += parts[j].c[ch];
            eye += parts[j].eye;
        }
        const float z = float(eye / double(j - i));
        out.push_back({parts[i].pixel, {float(sum[0] * inv), float(sum[1] * inv), float(sum[2] * inv),
                                        float(sum[3] * inv), z, z}});
        i = j;
    }
    return out;
}

std::vector<int> resolve_names(const std::vector<std::string>& wanted, const std::vector<std::string>& names,
                               const Scene& s, const char* what) {
    std::vector<int> r;
    for (const auto& w : wanted) {
        auto it = std::find(names.begin(), names.end(), w);
        if (it == names.end())
            throw Error(s.source + ": no " + what + " named '" + w + "'" + parenthesized(did_you_mean(w, names)));
        r.push_back(int(it - names.begin()));
    }
    return r;
}

// The vertex stage of a request: the chosen objects and lights, and their clipped
// triangles, whose bounds are the render's data window.
void start_frame(Frame& f, const Scene& scene, const RenderRequest& request) {
    f.scene = &scene;
    f.pass = request.pass;
    f.threads = request.threads;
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
    f.list.n_attr = lit_pass(f.pass) ? a_direct + 3 * int(scene.lights.size()) : a_col + 4;
    reserve_vertex_stage(scene, chosen, f.list.n_attr);
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        if (!chosen[i]) continue;
        DrawObject d;
        int index = int(f.objects.size());
        f.objects.push_back(d);
        build_object(f, scene.objects[i], index, f.objects.back(), f.list);
    }
}

// Shadow maps, only where a pass will read them: the colour pass on shadow-receiving lit
// objects, and the shadow pass for the measured lights.
void build_shadow_maps(Drawing& d, tbb::task_arena& arena) {
    const Frame& f = d.frame;
    const Scene& scene = *f.scene;
    d.map_of_light.assign(scene.lights.size(), -1);
    bool receivers = false;
    std::size_t shadow_bytes = 0;
    for (const DrawObject& o : f.objects) receivers |= o.obj->lit && o.obj->receive_shadows;
    if (lit_pass(f.pass) && receivers)
        for (std::size_t i = 0; i < scene.lights.size(); ++i) {
            const Light& l = scene.lights[i];
            if (!l.shadow.enabled || (f.pass == Pass::Shadow && !f.measured[i])) continue;
            shadow_bytes += shadow_map_bytes(scene, l);
            reserve_frame(scene, d.held, f.pass == Pass::Depth, shadow_bytes);
            d.map_of_light[i] = int(d.maps.size());
            d.maps.push_back(build_light_shadow(scene, l, arena));
        }
}

// GL order: every object as it comes, with its own state or the default one: comp's depth
// test and write, and premultiplied over for what is transparent.
void order_in_gl_order(Drawing& d) {
    for (std::size_t i = 0; i < d.frame.objects.size(); ++i) {
        const Object& o = *d.frame.objects[i].obj;
        d.in_order.push_back({int(i), o.cull});
        if (o.fragment) {
            d.states.push_back(*o.fragment);
            continue;
        }
        FragmentState st;
        st.depth_test = o.depth_test;
        st.depth_write = o.depth_write;
        st.blend = o.transparent;
        st.blending.dst_rgb = st.blending.dst_alpha = BlendFactor::OneMinusSrcAlpha;
        st.straight_source = false;
        d.states.push_back(st);
    }
}

// Drawing order: opaque objects in scene order; blended ones sorted back to front, or in
// scene order for order-independent transparency.
void order_objects(Drawing& d) {
    const Frame& f = d.frame;
    if (f.pass == Pass::Color)
        for (const DrawObject& o : f.objects) d.gl_order |= o.obj->fragment != nullptr;
    if (d.gl_order) {
        order_in_gl_order(d);
        return;
    }
    std::vector<int> blended;
    for (std::size_t i = 0; i < f.objects.size(); ++i) {
        const Object& o = *f.objects[i].obj;
        bool blend = o.transparent && (f.pass == Pass::Color || f.pass == Pass::Matte);
        (blend ? blended : d.opaque).push_back(int(i));
    }
    d.oit = f.scene->transparency == Transparency::OrderIndependent;
    if (!d.oit)
        // Back to front by the eye depth of each object's centre; ties keep scene order.
        std::stable_sort(blended.begin(), blended.end(),
                         [&](int a, int b) { return f.objects[std::size_t(a)].sort_z < f.objects[std::size_t(b)].sort_z; });
    for (int i : blended) {
        const Object& o = *f.objects[std::size_t(i)].obj;
        if (!d.oit && o.closed && o.cull == Cull::None) {
            d.transparent.push_back({i, Cull::Front});  // its far faces first...
            d.transparent.push_back({i, Cull::Back});   // ...then its near faces over them
        } else {
            d.transparent.push_back({i, o.cull});
        }
    }
}

// The fragment stage over all of out.data(), tile by tile, in parallel on `arena`; Z into
// out's depth channel when it has one. Each pixel's value depends on no tile boundary, so a
// band of rows drawn alone is the same as those rows of the whole (RenderBands).
void draw_tiles(const Drawing& d, Image& out, tbb::task_arena& arena) {
    const Box data = out.data();
    int tiles_x = (data.width() + tile_size - 1) / tile_size, tiles_y = (data.height() + tile_size - 1) / tile_size;
    arena.execute([&] {
        tbb::parallel_for(0, tiles_x * tiles_y, [&](int ti) {
            int tx = ti % tiles_x, ty = ti / tiles_x;
            Box tile{data.x0 + tx * tile_size, data.y0 + ty * tile_size, std::min(data.x1, data.x0 + (tx + 1) * tile_size),
                     std::min(data.y1, data.y0 + (ty + 1) * tile_size)};
            float* z = out.has_depth() ? out.depth_row(tile.y0) + (tile.x0 - data.x0) : nullptr;
            render_tile(d, tile, out.pixel(tile.x0, tile.y0), data.width() * 4, z);
        });
    });
}

}  // namespace

struct RenderPlan::Impl {
    Frame frame;
    comp::Box extent;
};

RenderPlan::RenderPlan(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RenderPlan::RenderPlan(RenderPlan&&) noexcept = default;
RenderPlan& RenderPlan::operator=(RenderPlan&&) noexcept = default;
RenderPlan::~RenderPlan() = default;

const comp::Box& RenderPlan::extent() const { return impl_->extent; }

comp::Box RenderPlan::display() const { return scene_display(*impl_->frame.scene); }

namespace {

// The threads a draw runs on: the request's, no more than the machine has (TBB fails on tens
// of thousands), or all.
int arena_threads(const Frame& f) {
    return f.threads > 0 ? std::min(f.threads, tbb::info::default_concurrency()) : tbb::task_arena::automatic;
}

// What every draw does before its tiles, the flat passes and the deep pass alike: the shadow
// maps, and the lit objects' light products (shade reads them for every lit fragment).
void prepare(Drawing& d, tbb::task_arena& arena) {
    d.tiles_at_once = arena.max_concurrency();
    build_shadow_maps(d, arena);
    if (lit_pass(d.frame.pass))
        for (const DrawObject& o : d.frame.objects) d.terms.push_back(lit_terms(*d.frame.scene, o.obj->material));
    for (const DrawObject& o : d.frame.objects) d.batched.push_back(batchable(d.frame, *o.obj));
}

}  // namespace

comp::Image RenderPlan::draw() const {
    const Frame& f = impl_->frame;
    if (f.pass == Pass::Deep) return comp::flatten(draw_deep());
    reserve_frame(*f.scene, impl_->extent, f.pass == Pass::Depth, 0);
    comp::Image out(display(), impl_->extent, Init::Uninitialized, f.pass == Pass::Depth);
    if (impl_->extent.empty()) return out;
    tbb::task_arena arena(arena_threads(f));
    Drawing d(f, impl_->extent);
    prepare(d, arena);
    order_objects(d);
    draw_tiles(d, out, arena);
    return out;
}

namespace {

// The deep pass over `data` (the plan's extent, or whole rows of it), its tiles in parallel.
comp::DeepImage deep_pass(const Drawing& d, const Box& data, const Box& display, tbb::task_arena& arena) {
    const Frame& f = d.frame;
    const int tiles_x = (data.width() + tile_size - 1) / tile_size, tiles_y = (data.height() + tile_size - 1) / tile_size;
    std::vector<Box> boxes;
    for (int ty = 0; ty < tiles_y; ++ty)
        for (int tx = 0; tx < tiles_x; ++tx)
            boxes.push_back({data.x0 + tx * tile_size, data.y0 + ty * tile_size,
                             std::min(data.x1, data.x0 + (tx + 1) * tile_size),
                             std::min(data.y1, data.y0 + (ty + 1) * tile_size)});
    std::vector<std::vector<std::pair<int, DeepSample>>> tiles(boxes.size());
    arena.execute([&] { tbb::parallel_for(0, int(boxes.size()), [&](int i) { tiles[std::size_t(i)] = deep_tile(d, boxes[std::size_t(i)]); }); });
    // Counts, offsets by prefix sum, then each tile's samples into place.
    std::vector<std::uint64_t> offsets(std::size_t(data.width()) * std::size_t(data.height()) + 1, 0);
    auto global = [&](const Box& b, int k) {
        const int w = b.width();
        return std::size_t(b.y0 + k / w - data.y0) * std::size_t(data.width()) + std::size_t(b.x0 + k % w - data.x0);
    };
    for (std::size_t t = 0; t < tiles.size(); ++t)
        for (const auto& [k, sample] : tiles[t]) ++offsets[global(boxes[t], k) + 1];
    for (std::size_t i = 1; i < offsets.size(); ++i) offsets[i] += offsets[i - 1];
    reserve_memory(checked_mul<std::size_t>(offsets.back(), sizeof(DeepSample), "a deep render's samples"),
                   f.scene->source + ": a deep render of " + std::to_string(offsets.back()) + " samples");
    std::vector<DeepSample> samples(offsets.back());
    std::vector<std::uint64_t> next(offsets.begin(), offsets.end() - 1);
    for (std::size_t t = 0; t < tiles.size(); ++t)
        for (const auto& [k, sample] : tiles[t]) samples[next[global(boxes[t], k)]++] = sample;
    return comp::DeepImage(display, data, std::move(offsets), std::move(samples));
}

}  // namespace

comp::DeepImage RenderPlan::draw_deep() const {
    const Frame& f = impl_->frame;
    if (f.pass != Pass::Deep) throw Error("draw_deep: the render's pass is " + std::string(pass_name(f.pass)) + ", not deep");
    reserve_frame(*f.scene, impl_->extent, false, 0);
    tbb::task_arena arena(arena_threads(f));
    Drawing d(f, impl_->extent);
    prepare(d, arena);
    return deep_pass(d, impl_->extent, display(), arena);
}

namespace {

// A render drawn a band of rows at a time, as comp::stream asks for them. What every band
// shares (the shadow maps, the lights' products, the drawing order) is made on the first
// band that has rows: a render the composite reads none of is never shaded.
class RenderBands : public comp::BandSource {
  public:
    RenderBands(const Frame& f, const Box& extent)
        : frame_(f),
          extent_(extent),
          arena_(arena_threads(f)) {}
    Box display() const override { return scene_display(*frame_.scene); }
    Box data() const override { return extent_; }
    bool has_depth() const override { return frame_.pass == Pass::Depth || frame_.pass == Pass::Deep; }
    std::size_t resident_bytes() const override {  // the shadow maps
        std::size_t bytes = 0;
        if (drawing_)
            for (std::size_t i = 0; i < drawing_->map_of_light.size(); ++i)
                if (drawing_->map_of_light[i] >= 0) bytes += shadow_map_bytes(*frame_.scene, frame_.scene->lights[i]);
        return bytes;
    }
    void read(comp::Image& band) override {
        const Box rows = band.data();
        if (rows.empty()) return;
        if (!(extent_.contains(rows) && rows.x0 == extent_.x0 && rows.x1 == extent_.x1))
            throw Error(frame_.scene->source + ": a band of a render must be whole rows of its data window " +
                        comp::to_string(extent_) + ", not " + comp::to_string(rows));
        if (!drawing_) {
            drawing_ = std::make_unique<Drawing>(frame_, extent_);
            drawing_->held = Box{};  // the bands are comp::stream's, reckoned there
            prepare(*drawing_, arena_);
            if (frame_.pass != Pass::Deep) order_objects(*drawing_);
        }
        if (frame_.pass == Pass::Deep)  // the band's deep samples, flattened as draw() flattens them all
            comp::flatten_into(deep_pass(*drawing_, rows, display(), arena_), band);
        else
            draw_tiles(*drawing_, band, arena_);
    }

  private:
    const Frame& frame_;
    Box extent_;
    tbb::task_arena arena_;
    std::unique_ptr<Drawing> drawing_;
};

}  // namespace

std::unique_ptr<comp::BandSource> RenderPlan::bands() const {
    return std::make_unique<RenderBands>(impl_->frame, impl_->extent);
}

RenderPlan plan(const Scene& scene, const RenderRequest& request) {
    auto impl = std::make_unique<RenderPlan::Impl>();
    start_frame(impl->frame, scene, request);
    impl->extent = intersect(impl->frame.list.bounds, scene_display(scene));
    return RenderPlan(std::move(impl));
}

comp::Image render(const Scene& scene, const RenderRequest& request) { return plan(scene, request).draw(); }

}  // namespace comp::raster

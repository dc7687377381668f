// comp::raster — built-in shapes (as glu/glut build them) and OBJ meshes (tinyobjloader).
// Every triangle is counter-clockwise seen from outside, so its front face points out.
#include <tiny_obj_loader.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "comp/error.h"
#include "comp/files.h"
#include "comp/limits.h"
#include "raster/obj_scan.h"
#include "raster/scene.h"
#include "raster/scene_limits.h"

namespace comp::raster {

namespace {

constexpr float pi = std::numbers::pi_v<float>;

int add_vertex(Mesh& m, Vec3 p, Vec3 n, Vec2 uv, Vec4 c = {1, 1, 1, 1}) {
    m.positions.push_back(p);
    m.normals.push_back(n);
    m.uvs.push_back(uv);
    m.colors.push_back(c);
    return int(m.positions.size()) - 1;
}

// A planar quad a, b, c, d counter-clockwise, as two triangles sharing the diagonal a-c.
void add_quad(Mesh& m, Vec3 a, Vec3 b, Vec3 c, Vec3 d, Vec3 n) {
    int i0 = add_vertex(m, a, n, {0, 0});
    int i1 = add_vertex(m, b, n, {1, 0});
    int i2 = add_vertex(m, c, n, {1, 1});
    int i3 = add_vertex(m, d, n, {0, 1});
    m.triangles.push_back({i0, i1, i2});
    m.triangles.push_back({i0, i2, i3});
}

}  // namespace

Mesh make_quad() {
    Mesh m;
    add_quad(m, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1});
    return m;
}

Mesh make_rect2d(float l, float r, float b, float t) {
    Mesh m;
    add_quad(m, {l, b, 0}, {r, b, 0}, {r, t, 0}, {l, t, 0}, {0, 0, 1});
    return m;
}

Mesh make_cube() {
    // glutSolidCube(1): faces at +-0.5, each with its own normal and a 0..1 texture square.
    Mesh m;
    const float h = 0.5f;
    add_quad(m, {-h, -h, h}, {h, -h, h}, {h, h, h}, {-h, h, h}, {0, 0, 1});      // +Z
    add_quad(m, {h, -h, -h}, {-h, -h, -h}, {-h, h, -h}, {h, h, -h}, {0, 0, -1}); // -Z
    add_quad(m, {h, -h, h}, {h, -h, -h}, {h, h, -h}, {h, h, h}, {1, 0, 0});      // +X
    add_quad(m, {-h, -h, -h}, {-h, -h, h}, {-h, h, h}, {-h, h, -h}, {-1, 0, 0}); // -X
    add_quad(m, {-h, h, h}, {h, h, h}, {h, h, -h}, {-h, h, -h}, {0, 1, 0});      // +Y
    add_quad(m, {-h, -h, -h}, {h, -h, -h}, {h, -h, h}, {-h, -h, h}, {0, -1, 0}); // -Y
    return m;
}

Mesh make_sphere(float radius, int slices, int stacks) {
    // gluSphere: z is the axis; slice i turns about z, stack j climbs from -z to +z.
    // Texture s follows the slices, t the stacks, as gluQuadricTexture gives them.
    Mesh m;
    for (int j = 0; j <= stacks; ++j) {
        float phi = pi * float(j) / float(stacks);  // 0 at -z
        float z = -std::cos(phi), r = std::sin(phi);
        for (int i = 0; i <= slices; ++i) {
            float theta = 2 * pi * float(i) / float(slices);
            Vec3 n{r * std::cos(theta), r * std::sin(theta), z};
            add_vertex(m, n * radius, n, {float(i) / float(slices), float(j) / float(stacks)});
        }
    }
    int row = slices + 1;
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i) {
            int a = j * row + i, b = a + 1, c = a + row + 1, d = a + row;
            // At the poles one half of the quad has zero area (a row of coincident
            // vertices); skip it rather than emit a degenerate triangle.
            if (j != 0) m.triangles.push_back({a, b, c});
            if (j != stacks - 1) m.triangles.push_back({a, c, d});
        }
    return m;
}

Mesh make_cylinder(float base, float top, float height, int slices, int stacks, bool caps) {
    // gluCylinder: from z = 0 (radius base) to z = height (radius top), open unless capped.
    Mesh m;
    float slope = (base - top) / height;  // the side normal leans by the radius change
    for (int j = 0; j <= stacks; ++j) {
        float v = float(j) / float(stacks);
        float r = base + (top - base) * v;
        for (int i = 0; i <= slices; ++i) {
            float theta = 2 * pi * float(i) / float(slices);
            float c = std::cos(theta), s = std::sin(theta);
            add_vertex(m, {r * c, r * s, height * v}, normalize({c, s, slope}),
                       {float(i) / float(slices), v});
        }
    }
    int row = slices + 1;
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i) {
            int a = j * row + i, b = a + 1, c = a + row + 1, d = a + row;
            m.triangles.push_back({a, b, c});
            m.triangles.push_back({a, c, d});
        }
    if (caps) {
        for (int end = 0; end < 2; ++end) {
            float z = end ? height : 0.f, r = end ? top : base;
            Vec3 n{0, 0, end ? 1.f : -1.f};
            if (r <= 0) continue;
            int centre = add_vertex(m, {0, 0, z}, n, {0.5f, 0.5f});
            int first = int(m.positions.size());
            for (int i = 0; i <= slices; ++i) {
                float theta = 2 * pi * float(i) / float(slices);
                float c = std::cos(theta), s = std::sin(theta);
                add_vertex(m, {r * c, r * s, z}, n, {0.5f + 0.5f * c, 0.5f + 0.5f * s});
            }
            for (int i = 0; i < slices; ++i) {
                // The top cap turns counter-clockwise seen from +z, the bottom from -z.
                if (end) m.triangles.push_back({centre, first + i, first + i + 1});
                else m.triangles.push_back({centre, first + i + 1, first + i});
            }
        }
    }
    return m;
}

Mesh make_stars(int count, unsigned seed, float radius, float size, Vec3 center) {
    // Small squares scattered uniformly over a sphere around `center`, each facing it, with a
    // random brightness in the vertex colour. A fixed seed gives the same sky every time.
    Mesh m;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (int k = 0; k < count; ++k) {
        float z = 2 * u(rng) - 1, theta = 2 * pi * u(rng);
        float r = std::sqrt(std::max(0.f, 1 - z * z));
        Vec3 d{r * std::cos(theta), r * std::sin(theta), z};
        float b = 0.3f + 0.7f * u(rng);
        Vec3 helper = std::abs(d.z) < 0.9f ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
        Vec3 e1 = normalize(cross(helper, d)) * (size * 0.5f), e2 = normalize(cross(d, e1)) * (size * 0.5f);
        Vec3 p = center + d * radius;
        Vec3 n = -d;  // faces the centre
        Vec4 c{b, b, b, 1};
        // Counter-clockwise seen from the centre (looking along +d).
        int i0 = add_vertex(m, p - e1 - e2, n, {0, 0}, c);
        int i1 = add_vertex(m, p - e1 + e2, n, {1, 0}, c);
        int i2 = add_vertex(m, p + e1 + e2, n, {1, 1}, c);
        int i3 = add_vertex(m, p + e1 - e2, n, {0, 1}, c);
        m.triangles.push_back({i0, i1, i2});
        m.triangles.push_back({i0, i2, i3});
    }
    return m;
}

void object_bounds(const Object& o, Vec3& lo, Vec3& hi) {
    lo = Vec3{std::numeric_limits<float>::infinity()};
    hi = Vec3{-std::numeric_limits<float>::infinity()};
    auto add = [&](Vec3 p) {
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    };
    if (o.is_line2d) {
        add(o.line_from);
        add(o.line_to);
    } else {
        for (const Vec3& p : o.mesh->positions) add(p);
    }
}

namespace {

// What parsing and building a mesh of these counts allocates: the text twice (tinyobjloader
// copies it), its attribute and index arrays, and the Mesh with one vertex per corner.
std::size_t obj_memory(const ObjCounts& c, std::size_t text_bytes) {
    std::size_t attributes = (c.positions + c.normals) * 3 * sizeof(float) + c.texcoords * 2 * sizeof(float);
    std::size_t indices = c.corners * sizeof(tinyobj::index_t) + c.triangles * 3 * sizeof(tinyobj::index_t);
    std::size_t mesh = c.triangles * (3 * (sizeof(Vec3) * 2 + sizeof(Vec2) + sizeof(Vec4)) + sizeof(std::array<int, 3>));
    return 2 * text_bytes + attributes + indices + mesh;
}

// Every value tinyobjloader parsed is finite, and every index it gives is in range (the
// scan has already made sure of it; this is the check where the values are used).
void check_parsed(const tinyobj::attrib_t& attrib, const std::vector<tinyobj::shape_t>& shapes, const std::string& path) {
    auto finite = [&](const std::vector<tinyobj::real_t>& v, std::size_t per, const char* what) {
        for (std::size_t i = 0; i < v.size(); ++i)
            if (!std::isfinite(v[i])) throw IoError(path, std::string(what) + " " + std::to_string(i / per + 1) + " is not a finite number");
    };
    finite(attrib.vertices, 3, "vertex position");
    finite(attrib.normals, 3, "vertex normal");
    finite(attrib.texcoords, 2, "texture coordinate");
    const std::size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3, nt = attrib.texcoords.size() / 2;
    for (const auto& shape : shapes)
        for (const auto& ix : shape.mesh.indices)
            if (ix.vertex_index < 0 || std::size_t(ix.vertex_index) >= nv || ix.normal_index >= int(nn) ||
                ix.texcoord_index >= int(nt) || ix.normal_index < -1 || ix.texcoord_index < -1)
                throw IoError(path, "a face index is out of range");
}

}  // namespace

Mesh load_obj(const std::string& path) { return parse_obj(read_file(path, memory_budget(), "OBJ mesh"), path); }

Mesh parse_obj(std::string text, const std::string& path) {
    ObjCounts counts = scan_obj(text, path);
    if (counts.triangles > limits::max_scene_triangles())
        throw IoError(path, std::to_string(counts.triangles) + " triangles; a scene has at most " +
                                std::to_string(limits::max_scene_triangles()) + " (raise it with COMP_MAX_TRIANGLES)");
    reserve_memory(obj_memory(counts, text.size()), path + ": an OBJ mesh of " + std::to_string(counts.triangles) + " triangles");
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    // From the text already read: tinyobjloader's own file reading would open whatever a
    // `mtllib` line names (a FIFO included); comp uses no materials from OBJ files.
    if (!reader.ParseFromString(text, "", config)) throw IoError(path, "cannot read OBJ: " + reader.Error());
    const auto& attrib = reader.GetAttrib();
    check_parsed(attrib, reader.GetShapes(), path);
    Mesh m;
    for (const auto& shape : reader.GetShapes()) {
        const auto& idx = shape.mesh.indices;
        for (std::size_t f = 0; f + 2 < idx.size(); f += 3) {
            Vec3 p[3];
            for (int k = 0; k < 3; ++k) {
                std::size_t vi = std::size_t(idx[f + k].vertex_index);  // in range: check_parsed
                p[k] = {attrib.vertices[3 * vi], attrib.vertices[3 * vi + 1], attrib.vertices[3 * vi + 2]};
            }
            // Without normals in the file, each face gets its geometric normal (flat look).
            Vec3 face = normalize(cross(p[1] - p[0], p[2] - p[0]));
            std::array<int, 3> tri;
            for (int k = 0; k < 3; ++k) {
                const auto& ix = idx[f + k];
                Vec3 n = face;
                const std::size_t ni = std::size_t(ix.normal_index), ti = std::size_t(ix.texcoord_index);
                if (ix.normal_index >= 0)
                    n = normalize({attrib.normals[3 * ni], attrib.normals[3 * ni + 1], attrib.normals[3 * ni + 2]});
                Vec2 uv{};
                if (ix.texcoord_index >= 0) uv = {attrib.texcoords[2 * ti], attrib.texcoords[2 * ti + 1]};
                tri[k] = add_vertex(m, p[k], n, uv);
            }
            m.triangles.push_back(tri);
        }
    }
    if (m.triangles.empty()) throw IoError(path, "OBJ file has no triangles");
    return m;
}

}  // namespace comp::raster

// comp::raster — the scene model: what scene.cpp parses and render.cpp draws. Everything
// here is validated and resolved (materials looked up, textures loaded and mipmapped,
// meshes built, lights placed in eye coordinates), so rendering cannot fail on content.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "comp/raster/render.h"
#include "raster/fragment_ops.h"
#include "raster/math.h"

namespace comp::raster {

// OpenGL has GL_MAX_LIGHTS = 8; the per-vertex (Gouraud) attributes are sized by it.
inline constexpr int max_lights = 8;

enum class Shading { Flat, Gouraud, Phong };
enum class Cull { None, Back, Front };
enum class Wrap { Repeat, ClampToEdge, ClampToBorder };
enum class Filter {
    Nearest, Linear,
    NearestMipmapNearest, LinearMipmapNearest, NearestMipmapLinear, LinearMipmapLinear
};
enum class TexEnv { Replace, Modulate, Decal, Blend };
enum class Transparency { Sorted, OrderIndependent };
enum class FogMode { None, Linear, Exp, Exp2 };
enum class LightType { Directional, Point, Spot };
// What the shadow pass's alpha measures: the share of all light lost (luminance), or the
// share of the measured lights' direct light that is blocked (coverage, a shadow catcher's).
enum class ShadowMatte { Luminance, Coverage };

// OpenGL's material defaults (glMaterial): ambient .2, diffuse .8, no specular or emission.
struct Material {
    Vec3 ambient{0.2f}, diffuse{0.8f}, specular{0.f}, emissive{0.f};
    float shininess = 0.f;  // the specular exponent n, 0..128
};

// One level of a texture: premultiplied linear RGBA, row 0 is t = 0 (OpenGL's bottom row).
struct MipLevel {
    int width = 0, height = 0;
    std::vector<float> rgba;
    const float* texel(int s, int t) const { return rgba.data() + (std::size_t(t) * width + s) * 4; }
};

struct Texture {
    std::vector<MipLevel> levels;  // levels[0] is the image; then halvings down to 1x1
    Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
    Vec4 border{0, 0, 0, 0};       // premultiplied
    Filter min_filter = Filter::LinearMipmapLinear, mag_filter = Filter::Linear;
    TexEnv env = TexEnv::Modulate;
    Vec3 env_color{0.f};           // GL_TEXTURE_ENV_COLOR for `blend`
    Mat4 matrix = Mat4::identity();  // the texture matrix, applied to (s, t, 0, 1)
    bool has_alpha = false;        // some texel has alpha < 1
};

// An indexed triangle mesh in object space; every attribute array has one entry per vertex.
struct Mesh {
    std::vector<Vec3> positions, normals;
    std::vector<Vec2> uvs;
    std::vector<Vec4> colors;  // straight RGBA per vertex (white when the shape has none)
    std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from outside
};

struct Object {
    std::string name;
    std::shared_ptr<const Mesh> mesh;
    // line2d: a segment whose width is in pixels, so its quad is built in window space.
    bool is_line2d = false;
    Vec3 line_from, line_to;
    float line_width = 1.f;

    Mat4 model = Mat4::identity();
    Material material;
    bool lit = true;
    Vec4 color{1, 1, 1, 1};     // unlit colour: straight RGBA, or premultiplied if below
    bool premultiplied = false; // color is (c, a) already multiplied: a = 0 adds light
    float alpha = 1.f;          // opacity
    std::shared_ptr<const Texture> texture;
    Shading shading = Shading::Phong;
    Cull cull = Cull::None;
    bool cast_shadows = true, receive_shadows = true;
    bool depth_test = true;
    bool depth_write = true;
    bool closed = false;        // a closed surface: drawn far faces first when transparent
    bool clamp_color = false;   // clamp the lit and the final colour to [0, 1] as GL's fixed function does
    // GL's per-fragment state (scissor, alpha, stencil, depth function, blending) when the
    // object sets any of it; null for the rest, which pay nothing for it.
    std::shared_ptr<const FragmentState> fragment;
    bool transparent = false;   // derived: needs blending (alpha, colour or texture alpha)
};

struct ShadowSettings {
    bool enabled = false;
    int size = 1024;                // the map is size x size texels
    float fov = 0.f;                // point/spot: degrees; 0 = spot: 2*cutoff, point: fitted
    bool has_frustum = false;       // directional: explicit ortho box in light coordinates
    std::array<float, 4> frustum{}; // left, right, bottom, top
    float near = 0.f, far = 0.f;    // 0 = fitted to the scene's bounds
    float bias_factor = 0.f, bias_units = 0.f;  // glPolygonOffset(factor, units)
    int pcf = 1;                    // kernel width in texels (1 = a single comparison)
    bool linear = false;            // each comparison GL_LINEAR: the bilinear weights of four texels
    bool has_at = false, has_up = false;  // point/spot: the map's view as the scene states it
    Vec3 at_world, up_world;        // gluLookAt(position, at, up) of the light's view, world space
};

struct Light {
    std::string name;
    LightType type = LightType::Point;
    Vec3 position_world, position_eye;    // point/spot
    Vec3 direction_world, direction_eye;  // directional: towards the light; spot: where it shines
    float cutoff = 180.f, exponent = 0.f;
    float cos_cutoff = -1.f;              // cos(cutoff), what the spot test compares with
    Vec3 ambient{0.f}, diffuse{1.f}, specular{1.f};
    float k0 = 1.f, k1 = 0.f, k2 = 0.f;
    ShadowSettings shadow;
};

struct Fog {
    FogMode mode = FogMode::None;
    Vec3 color{0.f};
    float start = 0.f, end = 1.f, density = 1.f;
};

struct Camera {
    bool orthographic = false;
    Mat4 view = Mat4::identity();
    Mat4 projection = Mat4::identity();
};

class Scene {
  public:
    std::string source;  // the file name, for messages
    int width = 256, height = 256;
    int samples = 1;
    Camera camera;
    Vec3 global_ambient{0.2f};  // GL_LIGHT_MODEL_AMBIENT's default
    Fog fog;
    Transparency transparency = Transparency::Sorted;
    ShadowMatte shadow_matte = ShadowMatte::Luminance;
    // GL_DITHER: an 8-bit file written from this scene's renders is dithered (ReadReport::
    // dither, WriteOptions::dither); the float images render() returns never are.
    bool dither = false;
    std::vector<Light> lights;
    std::vector<Object> objects;
};

// The classic material table (shared/data/materials.csv), by name.
const Material* find_material(std::string_view name);
std::vector<std::string> material_names();

// A note after a scene or request message, in parentheses: " (did you mean 'ruby'?)" for
// comp::did_you_mean's "did you mean 'ruby'?", and "" for no note.
inline std::string parenthesized(const std::string& note) { return note.empty() ? note : " (" + note + ")"; }

// Built-in shapes (mesh.cpp), in object space.
Mesh make_quad();
Mesh make_cube();
Mesh make_sphere(float radius, int slices, int stacks);
Mesh make_cylinder(float base, float top, float height, int slices, int stacks, bool caps);
Mesh make_rect2d(float left, float right, float bottom, float top);
Mesh make_stars(int count, unsigned seed, float radius, float size, Vec3 center);
// Throws comp::Error naming the file (raster/obj_scan.h says what is checked).
Mesh load_obj(const std::string& path);
// The same for an OBJ file's text; `path` names it in messages.
Mesh parse_obj(std::string text, const std::string& path);
// The box around an object's vertices in its own space (for sorting and light frusta).
void object_bounds(const Object& o, Vec3& lo, Vec3& hi);

}  // namespace comp::raster

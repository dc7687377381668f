// llvmpipe through OSMesa drawing a comp scene (gl_peer.h says what is translated how).
#define GL_GLEXT_PROTOTYPES 1
#include "bench/gl_peer.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "raster/scene.h"
#include "raster/shadow.h"

using namespace comp::raster;

namespace {

const char* vertex_shader = R"(#version 120
uniform mat4 u_mv, u_nm, u_proj;
varying vec3 v_pos, v_nrm;
varying vec2 v_uv;
void main() {
    vec4 p = u_mv * gl_Vertex;
    v_pos = p.xyz;
    v_nrm = normalize(mat3(u_nm) * gl_Normal);
    v_uv = gl_MultiTexCoord0.xy;
    gl_Position = u_proj * p;
}
)";

// comp's light_fragment(), apply_texture(modulate), fog and shadow lookup, per fragment.
const char* fragment_shader = R"(#version 120
uniform int u_nlights;
uniform int u_type[8];
uniform vec3 u_lpos[8], u_ldir[8], u_lamb[8], u_ldif[8], u_lspec[8], u_latt[8];
uniform float u_lcos[8], u_lexp[8];
uniform int u_shadow_light, u_receive, u_pcf;
uniform float u_map_size;
uniform mat4 u_eye_to_clip;
uniform sampler2DShadow u_shadow;
uniform vec3 u_mamb, u_mdif, u_mspec, u_memi, u_gamb;
uniform float u_shin, u_alpha;
uniform int u_textured, u_fog, u_peel;
uniform sampler2D u_tex, u_prev_depth, u_opaque_depth;
uniform vec3 u_fogc;
uniform float u_fstart, u_fend, u_fdens;
uniform vec2 u_vp;
varying vec3 v_pos, v_nrm;
varying vec2 v_uv;

float visibility(vec3 p) {
    vec4 c = u_eye_to_clip * vec4(p, 1.0);
    if (c.w <= 0.0) return 1.0;
    vec3 n = c.xyz / c.w;
    float z = (n.z + 1.0) * 0.5;
    if (!(n.x >= -1.0 && n.x <= 1.0 && n.y >= -1.0 && n.y <= 1.0 && z <= 1.0)) return 1.0;
    float tx = (n.x + 1.0) * 0.5 * u_map_size, ty = (1.0 - n.y) * 0.5 * u_map_size;
    float i0 = floor(tx - 0.5 * float(u_pcf) + 0.5), j0 = floor(ty - 0.5 * float(u_pcf) + 0.5);
    float lit = 0.0;
    for (int j = 0; j < u_pcf; ++j)
        for (int i = 0; i < u_pcf; ++i) {
            float x = i0 + float(i), y = j0 + float(j);
            if (x < 0.0 || y < 0.0 || x >= u_map_size || y >= u_map_size) { lit += 1.0; continue; }
            // comp's map rows go down; GL's go up.
            lit += shadow2D(u_shadow, vec3((x + 0.5) / u_map_size, (u_map_size - y - 0.5) / u_map_size, z)).r;
        }
    return lit / float(u_pcf * u_pcf);
}

void main() {
    if (u_peel == 1) {
        vec2 at = gl_FragCoord.xy / u_vp;
        if (gl_FragCoord.z <= texture2D(u_prev_depth, at).r) discard;
        if (!(gl_FragCoord.z < texture2D(u_opaque_depth, at).r)) discard;
    }
    vec3 p = v_pos, n = normalize(v_nrm), v = normalize(-p);
    vec3 c = u_memi + u_mamb * u_gamb;
    for (int i = 0; i < u_nlights; ++i) {
        vec3 L;
        float k = 1.0;
        if (u_type[i] == 0) {
            L = u_ldir[i];
        } else {
            vec3 to_light = u_lpos[i] - p;
            float d = length(to_light);
            L = d > 0.0 ? to_light / d : vec3(0.0, 0.0, 1.0);
            k = 1.0 / (u_latt[i].x + u_latt[i].y * d + u_latt[i].z * d * d);
            if (u_type[i] == 2) {
                float cs = dot(-L, u_ldir[i]);
                k *= cs < u_lcos[i] ? 0.0 : (u_lexp[i] == 0.0 ? 1.0 : pow(max(cs, 0.0), u_lexp[i]));
            }
        }
        c += k * (u_mamb * u_lamb[i]);
        float ndotl = dot(n, L);
        if (ndotl > 0.0) {
            vec3 direct = ndotl * (u_mdif * u_ldif[i]);
            float ndoth = max(dot(n, normalize(L + v)), 0.0);
            direct += (u_shin == 0.0 ? 1.0 : pow(ndoth, u_shin)) * (u_mspec * u_lspec[i]);
            float vis = (u_receive == 1 && i == u_shadow_light) ? visibility(p) : 1.0;
            c += vis * k * direct;
        }
    }
    float a = u_alpha;
    if (u_textured == 1) {
        vec4 t = texture2D(u_tex, v_uv);
        c *= t.a > 0.0 ? t.rgb / t.a : vec3(0.0);
        a *= t.a;
    }
    vec4 o = vec4(c * a, a);
    if (u_fog != 0) {
        float d = length(p), f;
        if (u_fog == 1) f = (u_fend - d) / (u_fend - u_fstart);
        else if (u_fog == 2) f = exp(-u_fdens * d);
        else f = exp(-(u_fdens * d) * (u_fdens * d));
        f = clamp(f, 0.0, 1.0);
        o.rgb = f * o.rgb + (1.0 - f) * u_fogc * o.a;
    }
    gl_FragColor = o;
}
)";

// Depth only: the casters from the light.
const char* depth_vertex_shader = R"(#version 120
uniform mat4 u_mvp;
void main() { gl_Position = u_mvp * gl_Vertex; }
)";
const char* depth_fragment_shader = R"(#version 120
void main() { gl_FragColor = vec4(1.0); }
)";

// A full-frame copy of a texture, for compositing peeled layers.
const char* copy_vertex_shader = R"(#version 120
void main() { gl_Position = gl_Vertex; }
)";
const char* copy_fragment_shader = R"(#version 120
uniform sampler2D u_src;
uniform vec2 u_vp;
void main() { gl_FragColor = texture2D(u_src, gl_FragCoord.xy / u_vp); }
)";

GLuint compile(GLenum kind, const char* text, std::string& error) {
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &text, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        error += log;
    }
    return s;
}

GLuint program(const char* vs, const char* fs, std::string& error) {
    GLuint p = glCreateProgram();
    glAttachShader(p, compile(GL_VERTEX_SHADER, vs, error));
    glAttachShader(p, compile(GL_FRAGMENT_SHADER, fs, error));
    glLinkProgram(p);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) error += "link failed";
    return p;
}

// comp's Mat4 is m[row][col]: uploaded with transpose = GL_TRUE.
void set_matrix(GLuint p, const char* name, const Mat4& m) {
    glUniformMatrix4fv(glGetUniformLocation(p, name), 1, GL_TRUE, &m.m[0][0]);
}
void set_vec3(GLuint p, const char* name, Vec3 v) { glUniform3f(glGetUniformLocation(p, name), v.x, v.y, v.z); }
void set_vec3_at(GLuint p, const char* name, int i, Vec3 v) {
    std::string n = std::string(name) + "[" + std::to_string(i) + "]";
    glUniform3f(glGetUniformLocation(p, n.c_str()), v.x, v.y, v.z);
}
void set_float(GLuint p, const char* name, float v) { glUniform1f(glGetUniformLocation(p, name), v); }
void set_int(GLuint p, const char* name, int v) { glUniform1i(glGetUniformLocation(p, name), v); }

// A mesh as client-side triangle arrays (uvs already through the texture matrix).
struct GlMesh {
    std::vector<float> pos, nrm, uv;
    std::vector<unsigned> idx;
};

GlMesh gl_mesh(const Object& o) {
    GlMesh g;
    const Mesh& m = *o.mesh;
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        for (int k = 0; k < 3; ++k) g.pos.push_back(m.positions[i][k]), g.nrm.push_back(m.normals[i][k]);
        Vec4 t{m.uvs[i].x, m.uvs[i].y, 0.f, 1.f};
        if (o.texture) t = o.texture->matrix * t;
        g.uv.push_back(t.x / t.w), g.uv.push_back(t.y / t.w);
    }
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) g.idx.push_back(unsigned(t[k]));
    return g;
}

void draw_mesh(const GlMesh& g) {
    glVertexPointer(3, GL_FLOAT, 0, g.pos.data());
    glNormalPointer(GL_FLOAT, 0, g.nrm.data());
    glTexCoordPointer(2, GL_FLOAT, 0, g.uv.data());
    glDrawElements(GL_TRIANGLES, GLsizei(g.idx.size()), GL_UNSIGNED_INT, g.idx.data());
}

GLuint make_texture(const Texture& t) {
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    for (std::size_t l = 0; l < t.levels.size(); ++l)
        glTexImage2D(GL_TEXTURE_2D, GLint(l), GL_RGBA32F, t.levels[l].width, t.levels[l].height, 0, GL_RGBA, GL_FLOAT,
                     t.levels[l].rgba.data());
    const GLenum filters[] = {GL_NEAREST, GL_LINEAR, GL_NEAREST_MIPMAP_NEAREST, GL_LINEAR_MIPMAP_NEAREST,
                              GL_NEAREST_MIPMAP_LINEAR, GL_LINEAR_MIPMAP_LINEAR};
    const GLenum wraps[] = {GL_REPEAT, GL_CLAMP_TO_EDGE, GL_CLAMP_TO_BORDER};
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GLint(filters[int(t.min_filter)]));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GLint(filters[int(t.mag_filter)]));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GLint(wraps[int(t.wrap_s)]));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GLint(wraps[int(t.wrap_t)]));
    glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, &t.border.x);
    return id;
}

GLuint make_depth_texture(int w, int h, bool compare) {
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (compare) {
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_R_TO_TEXTURE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    }
    return id;
}

GLuint make_color_texture(int w, int h) {
    GLuint id;
    glGenTextures(1, &id);
    glBindTexture(GL_TEXTURE_2D, id);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return id;
}

GLuint make_fbo(GLuint color, GLuint depth) {
    GLuint f;
    glGenFramebuffers(1, &f);
    glBindFramebuffer(GL_FRAMEBUFFER, f);
    if (color) glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
    else glDrawBuffer(GL_NONE), glReadBuffer(GL_NONE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
    return f;
}

// One drawn object: its mesh, texture and the faces to cull in this draw.
struct GlItem {
    int object;
    GLenum cull;  // 0 = none
};

struct GlScene {
    const Scene* scene = nullptr;
    std::vector<GlMesh> meshes;
    std::vector<GLuint> textures;
    std::vector<GlItem> opaque, transparent;
    GLuint lit = 0, depth = 0, copy = 0;
    int shadow_light = -1;
    ShadowMap map;  // comp's own map: only its size and matrix are used
    GLuint map_tex = 0, map_fbo = 0;
    int width = 0, height = 0;
    std::string error;
};

GLenum gl_cull(Cull c) { return c == Cull::Back ? GL_BACK : c == Cull::Front ? GL_FRONT : 0; }

// comp's drawing order: opaque in scene order, transparent back to front by the eye depth of
// the bounds' centre (closed ones far faces first), or in scene order for depth peeling.
void order(GlScene& g) {
    const Scene& s = *g.scene;
    std::vector<std::pair<float, int>> blended;
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
        const Object& o = s.objects[i];
        if (!o.transparent) {
            g.opaque.push_back({int(i), gl_cull(o.cull)});
            continue;
        }
        Vec3 lo, hi;
        object_bounds(o, lo, hi);
        blended.push_back({(s.camera.view * o.model).point((lo + hi) * 0.5f).z, int(i)});
    }
    bool oit = s.transparency == Transparency::OrderIndependent;
    if (!oit) std::stable_sort(blended.begin(), blended.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (auto& [z, i] : blended) {
        const Object& o = s.objects[std::size_t(i)];
        if (!oit && o.closed && o.cull == Cull::None) {
            g.transparent.push_back({i, GL_FRONT});
            g.transparent.push_back({i, GL_BACK});
        } else {
            g.transparent.push_back({i, gl_cull(o.cull)});
        }
    }
}

void set_lights(const GlScene& g) {
    const Scene& s = *g.scene;
    GLuint p = g.lit;
    set_int(p, "u_nlights", int(s.lights.size()));
    for (std::size_t i = 0; i < s.lights.size(); ++i) {
        const Light& l = s.lights[i];
        int k = int(i);
        std::string n = "u_type[" + std::to_string(i) + "]";
        glUniform1i(glGetUniformLocation(p, n.c_str()), int(l.type));
        set_vec3_at(p, "u_lpos", k, l.position_eye);
        set_vec3_at(p, "u_ldir", k, l.direction_eye);
        set_vec3_at(p, "u_lamb", k, l.ambient);
        set_vec3_at(p, "u_ldif", k, l.diffuse);
        set_vec3_at(p, "u_lspec", k, l.specular);
        set_vec3_at(p, "u_latt", k, {l.k0, l.k1, l.k2});
        n = "u_lcos[" + std::to_string(i) + "]";
        glUniform1f(glGetUniformLocation(p, n.c_str()), l.cos_cutoff);
        n = "u_lexp[" + std::to_string(i) + "]";
        glUniform1f(glGetUniformLocation(p, n.c_str()), l.exponent);
    }
    set_vec3(p, "u_gamb", s.global_ambient);
    const Fog& f = s.fog;
    set_int(p, "u_fog", int(f.mode));
    set_vec3(p, "u_fogc", f.color);
    set_float(p, "u_fstart", f.start), set_float(p, "u_fend", f.end), set_float(p, "u_fdens", f.density);
    set_int(p, "u_shadow_light", g.shadow_light);
    set_matrix(p, "u_proj", s.camera.projection);
    set_matrix(p, "u_eye_to_clip", g.map.eye_to_clip);
    set_float(p, "u_map_size", float(g.map.size));
    set_int(p, "u_pcf", g.map.pcf);
    set_int(p, "u_tex", 0), set_int(p, "u_shadow", 1), set_int(p, "u_prev_depth", 2), set_int(p, "u_opaque_depth", 3);
    glUniform2f(glGetUniformLocation(p, "u_vp"), float(g.width), float(g.height));
}

void draw_object(const GlScene& g, const GlItem& item) {
    const Object& o = g.scene->objects[std::size_t(item.object)];
    GLuint p = g.lit;
    Mat4 mv = g.scene->camera.view * o.model;
    set_matrix(p, "u_mv", mv);
    set_matrix(p, "u_nm", transpose(inverse(mv)));
    const Material& m = o.material;
    set_vec3(p, "u_mamb", m.ambient), set_vec3(p, "u_mdif", m.diffuse), set_vec3(p, "u_mspec", m.specular);
    set_vec3(p, "u_memi", m.emissive);
    set_float(p, "u_shin", m.shininess);
    set_float(p, "u_alpha", o.alpha);
    set_int(p, "u_receive", o.receive_shadows ? 1 : 0);
    set_int(p, "u_textured", o.texture ? 1 : 0);
    if (o.texture) glActiveTexture(GL_TEXTURE0), glBindTexture(GL_TEXTURE_2D, g.textures[std::size_t(item.object)]);
    if (item.cull) glEnable(GL_CULL_FACE), glCullFace(item.cull);
    else glDisable(GL_CULL_FACE);
    draw_mesh(g.meshes[std::size_t(item.object)]);
}

// Pass 1: the casters' depth from the light, glPolygonOffset(factor, units).
void draw_shadow_map(const GlScene& g) {
    const Scene& s = *g.scene;
    const Light& l = s.lights[std::size_t(g.shadow_light)];
    glBindFramebuffer(GL_FRAMEBUFFER, g.map_fbo);
    glViewport(0, 0, g.map.size, g.map.size);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST), glDepthFunc(GL_LESS), glDepthMask(GL_TRUE), glDisable(GL_CULL_FACE);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(l.shadow.bias_factor, l.shadow.bias_units);
    glUseProgram(g.depth);
    Mat4 world_to_clip = g.map.eye_to_clip * s.camera.view;
    for (std::size_t i = 0; i < s.objects.size(); ++i) {
        if (!s.objects[i].cast_shadows) continue;
        set_matrix(g.depth, "u_mvp", world_to_clip * s.objects[i].model);
        draw_mesh(g.meshes[i]);
    }
    glDisable(GL_POLYGON_OFFSET_FILL);
    glViewport(0, 0, g.width, g.height);
    glActiveTexture(GL_TEXTURE1), glBindTexture(GL_TEXTURE_2D, g.map_tex), glActiveTexture(GL_TEXTURE0);
}

void draw_copy(const GlScene& g, GLuint tex) {
    glUseProgram(g.copy);
    set_int(g.copy, "u_src", 0);
    glUniform2f(glGetUniformLocation(g.copy, "u_vp"), float(g.width), float(g.height));
    glActiveTexture(GL_TEXTURE0), glBindTexture(GL_TEXTURE_2D, tex);
    glDisable(GL_CULL_FACE), glDisable(GL_DEPTH_TEST);
    const float quad[] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
    glDisableClientState(GL_NORMAL_ARRAY), glDisableClientState(GL_TEXTURE_COORD_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, quad);
    glDrawArrays(GL_QUADS, 0, 4);
    glEnableClientState(GL_NORMAL_ARRAY), glEnableClientState(GL_TEXTURE_COORD_ARRAY);
}

// The peeling buffers, made once.
struct Peel {
    GLuint opaque_color = 0, opaque_depth = 0, opaque_fbo = 0;
    GLuint layer_color = 0, layer_depth[2] = {0, 0}, layer_fbo[2] = {0, 0};
    GLuint acc_color = 0, acc_fbo = 0, zero_depth = 0, query = 0;
};

Peel make_peel(int w, int h) {
    Peel p;
    p.opaque_color = make_color_texture(w, h), p.opaque_depth = make_depth_texture(w, h, false);
    p.opaque_fbo = make_fbo(p.opaque_color, p.opaque_depth);
    p.layer_color = make_color_texture(w, h);
    for (int i = 0; i < 2; ++i) {
        p.layer_depth[i] = make_depth_texture(w, h, false);
        p.layer_fbo[i] = make_fbo(p.layer_color, p.layer_depth[i]);
    }
    p.acc_color = make_color_texture(w, h);
    GLuint acc_depth = make_depth_texture(w, h, false);
    p.acc_fbo = make_fbo(p.acc_color, acc_depth);
    p.zero_depth = make_depth_texture(w, h, false);
    GLuint zf = make_fbo(0, p.zero_depth);
    glBindFramebuffer(GL_FRAMEBUFFER, zf);
    glClearDepth(0.0), glClear(GL_DEPTH_BUFFER_BIT), glClearDepth(1.0);
    glGenQueries(1, &p.query);
    return p;
}

// Order-independent transparency by depth peeling: each layer is the nearest transparent
// surface behind the previous one (and in front of the opaque depth), composited front to
// back under what is already there (the lecture's glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE)),
// until a layer draws no sample; then the sum goes over the opaque picture.
void draw_peeled(const GlScene& g, const Peel& p) {
    glBindFramebuffer(GL_FRAMEBUFFER, p.opaque_fbo);
    glClearColor(0, 0, 0, 0), glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST), glDepthFunc(GL_LESS), glDepthMask(GL_TRUE), glDisable(GL_BLEND);
    glUseProgram(g.lit);
    set_int(g.lit, "u_peel", 0);
    for (const GlItem& it : g.opaque) draw_object(g, it);
    glBindFramebuffer(GL_FRAMEBUFFER, p.acc_fbo);
    glClear(GL_COLOR_BUFFER_BIT);
    GLuint prev = p.zero_depth;
    for (int layer = 0;; ++layer) {
        glBindFramebuffer(GL_FRAMEBUFFER, p.layer_fbo[layer & 1]);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_DEPTH_TEST), glDepthMask(GL_TRUE), glDisable(GL_BLEND);
        glUseProgram(g.lit);
        set_int(g.lit, "u_peel", 1);
        glActiveTexture(GL_TEXTURE2), glBindTexture(GL_TEXTURE_2D, prev);
        glActiveTexture(GL_TEXTURE3), glBindTexture(GL_TEXTURE_2D, p.opaque_depth);
        glActiveTexture(GL_TEXTURE0);
        glBeginQuery(GL_SAMPLES_PASSED, p.query);
        for (const GlItem& it : g.transparent) draw_object(g, it);
        glEndQuery(GL_SAMPLES_PASSED);
        GLuint samples = 0;
        glGetQueryObjectuiv(p.query, GL_QUERY_RESULT, &samples);
        if (samples == 0) break;
        glBindFramebuffer(GL_FRAMEBUFFER, p.acc_fbo);
        glEnable(GL_BLEND), glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE);
        draw_copy(g, p.layer_color);
        prev = p.layer_depth[layer & 1];
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDisable(GL_BLEND);
    draw_copy(g, p.opaque_color);
    glEnable(GL_BLEND), glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    draw_copy(g, p.acc_color);
}

void draw_sorted(const GlScene& g) {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glClearColor(0, 0, 0, 0), glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(g.lit);
    set_int(g.lit, "u_peel", 0);
    glEnable(GL_DEPTH_TEST), glDepthFunc(GL_LESS), glDepthMask(GL_TRUE), glDisable(GL_BLEND);
    for (const GlItem& it : g.opaque) draw_object(g, it);
    glEnable(GL_BLEND), glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA), glDepthMask(GL_FALSE);
    for (const GlItem& it : g.transparent) draw_object(g, it);
    glDepthMask(GL_TRUE), glDisable(GL_BLEND);
}

bool prepare(GlScene& g, const Scene& s) {
    g.scene = &s;
    g.width = s.width, g.height = s.height;
    for (const Object& o : s.objects) {
        if (!o.lit || o.is_line2d || o.premultiplied || (o.texture && o.texture->env != TexEnv::Modulate)) {
            g.error = "object '" + o.name + "' uses what the GL peer does not translate";
            return false;
        }
        g.meshes.push_back(gl_mesh(o));
        g.textures.push_back(o.texture ? make_texture(*o.texture) : 0);
    }
    order(g);
    g.lit = program(vertex_shader, fragment_shader, g.error);
    g.depth = program(depth_vertex_shader, depth_fragment_shader, g.error);
    g.copy = program(copy_vertex_shader, copy_fragment_shader, g.error);
    for (std::size_t i = 0; i < s.lights.size(); ++i) {
        if (!s.lights[i].shadow.enabled) continue;
        tbb::task_arena arena(1);
        LightShadow ls = build_light_shadow(s, s.lights[i], arena);
        if (g.shadow_light >= 0 || ls.faces.size() != 1) {
            g.error = "the GL peer draws one single-map shadow only";
            return false;
        }
        g.shadow_light = int(i);
        g.map.size = ls.faces[0].size, g.map.pcf = ls.faces[0].pcf, g.map.eye_to_clip = ls.faces[0].eye_to_clip;
        g.map_tex = make_depth_texture(g.map.size, g.map.size, true);
        g.map_fbo = make_fbo(0, g.map_tex);
    }
    glEnableClientState(GL_VERTEX_ARRAY), glEnableClientState(GL_NORMAL_ARRAY);
    glEnableClientState(GL_TEXTURE_COORD_ARRAY);
    glUseProgram(g.lit);
    set_lights(g);
    return g.error.empty();
}

// The child's work: a context on `buffer`, the scene drawn reps + 1 times.
void run_child(const Scene& s, int reps, bool bytes, float* buffer, double* ms, double* cpu_ms, char* error,
               std::size_t error_size) {
    auto fail = [&](const std::string& e) { std::strncpy(error, e.c_str(), error_size - 1); };
    const int attrs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 0, 0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attrs, nullptr);
    if (!ctx) return fail("OSMesaCreateContextAttribs failed");
    if (!OSMesaMakeCurrent(ctx, buffer, bytes ? GL_UNSIGNED_BYTE : GL_FLOAT, s.width, s.height))
        return fail("OSMesaMakeCurrent failed");
    GlScene g;
    if (!prepare(g, s)) return fail(g.error);
    glViewport(0, 0, s.width, s.height);
    bool oit = s.transparency == Transparency::OrderIndependent;
    Peel peel;
    if (oit) peel = make_peel(s.width, s.height);
    for (int r = 0; r <= reps; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        std::clock_t c0 = std::clock();
        if (g.shadow_light >= 0) draw_shadow_map(g);
        if (oit) draw_peeled(g, peel);
        else draw_sorted(g);
        glFinish();
        if (r == 0) continue;
        ms[r - 1] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        cpu_ms[r - 1] = double(std::clock() - c0) * 1000.0 / CLOCKS_PER_SEC;
    }
    if (GLenum e = glGetError(); e != GL_NO_ERROR) fail("GL error " + std::to_string(e));
    OSMesaDestroyContext(ctx);
}

}  // namespace

GlRun render_with_llvmpipe(const Scene& s, int threads, int reps, bool byte_buffer) {
    GlRun run;
    const std::size_t pixels = std::size_t(s.width) * s.height, error_size = 1024;
    const std::size_t bytes = pixels * 16 + 2 * std::size_t(reps) * sizeof(double) + error_size;
    void* shared = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) return {"mmap failed", {}, {}, {}};
    auto* buffer = static_cast<float*>(shared);
    auto* ms = reinterpret_cast<double*>(buffer + pixels * 4);
    double* cpu_ms = ms + reps;
    char* error = reinterpret_cast<char*>(cpu_ms + reps);
    error[0] = 0;
    pid_t pid = fork();
    if (pid == 0) {
        setenv("LP_NUM_THREADS", std::to_string(threads > 1 ? threads : 0).c_str(), 1);
        run_child(s, reps, byte_buffer, buffer, ms, cpu_ms, error, error_size);
        _exit(0);
    }
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) run.error = "the GL child failed";
    else if (error[0]) run.error = error;
    if (run.error.empty()) {
        run.ms.assign(ms, ms + reps);
        run.cpu_ms.assign(cpu_ms, cpu_ms + reps);
    }
    if (run.error.empty() && !byte_buffer) {
        // GL's row 0 is the bottom.
        run.rgba.resize(pixels * 4);
        for (int y = 0; y < s.height; ++y)
            std::memcpy(run.rgba.data() + std::size_t(y) * s.width * 4,
                        buffer + std::size_t(s.height - 1 - y) * s.width * 4, std::size_t(s.width) * 16);
    }
    munmap(shared, bytes);
    return run;
}

// comp::raster — scene files (JSON, nlohmann) into the validated scene model.
//
// Every value is read through Fields, which knows the JSON path it is at, so a problem is
// reported as "<file>: objects[2].material: unknown material 'rubyy' (did you mean 'ruby'?)".
// Every key a reader asks about is "known"; when an object is finished, any key nobody
// asked about is an error with a did-you-mean: a typo must never be silently ignored.
// docs/scene-format.md documents every field read here.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <unordered_set>

#include "comp/error.h"
#include "comp/files.h"
#include "comp/io.h"
#include "comp/suggest.h"
#include "raster/scene.h"
#include "raster/scene_json.h"
#include "raster/scene_limits.h"
#include "raster/texture.h"

namespace comp::raster {

using json = nlohmann::json;

// ---- The material table ------------------------------------------------------------------
// From shared/data/materials.csv. The CSV's shininess column is already the exponent
// n = shine * 128 (76.8 = 0.6 * 128), so it is used as GL_SHININESS directly.
namespace {
struct NamedMaterial {
    const char* name;
    Material m;
};
const NamedMaterial material_table[] = {
    {"emerald", {{0.0215f, 0.1745f, 0.0215f}, {0.07568f, 0.61424f, 0.07568f}, {0.633f, 0.727811f, 0.633f}, Vec3{0.f}, 76.8f}},
    {"jade", {{0.135f, 0.2225f, 0.1575f}, {0.54f, 0.89f, 0.63f}, {0.316228f, 0.316228f, 0.316228f}, Vec3{0.f}, 12.8f}},
    {"obsidian", {{0.05375f, 0.05f, 0.06625f}, {0.18275f, 0.17f, 0.22525f}, {0.332741f, 0.328634f, 0.346435f}, Vec3{0.f}, 38.4f}},
    {"pearl", {{0.25f, 0.20725f, 0.20725f}, {1.f, 0.829f, 0.829f}, {0.296648f, 0.296648f, 0.296648f}, Vec3{0.f}, 11.264f}},
    {"ruby", {{0.1745f, 0.01175f, 0.01175f}, {0.61424f, 0.04136f, 0.04136f}, {0.727811f, 0.626959f, 0.626959f}, Vec3{0.f}, 76.8f}},
    {"turquoise", {{0.1f, 0.18725f, 0.1745f}, {0.396f, 0.74151f, 0.69102f}, {0.297254f, 0.30829f, 0.306678f}, Vec3{0.f}, 12.8f}},
    {"brass", {{0.329412f, 0.223529f, 0.027451f}, {0.780392f, 0.568627f, 0.113725f}, {0.992157f, 0.941176f, 0.807843f}, Vec3{0.f}, 27.8974f}},
    {"bronze", {{0.2125f, 0.1275f, 0.054f}, {0.714f, 0.4284f, 0.18144f}, {0.393548f, 0.271906f, 0.166721f}, Vec3{0.f}, 25.6f}},
    {"chrome", {{0.25f, 0.25f, 0.25f}, {0.4f, 0.4f, 0.4f}, {0.774597f, 0.774597f, 0.774597f}, Vec3{0.f}, 76.8f}},
    {"copper", {{0.19125f, 0.0735f, 0.0225f}, {0.7038f, 0.27048f, 0.0828f}, {0.256777f, 0.137622f, 0.086014f}, Vec3{0.f}, 12.8f}},
    {"gold", {{0.24725f, 0.1995f, 0.0745f}, {0.75164f, 0.60648f, 0.22648f}, {0.628281f, 0.555802f, 0.366065f}, Vec3{0.f}, 51.2f}},
    {"silver", {{0.19225f, 0.19225f, 0.19225f}, {0.50754f, 0.50754f, 0.50754f}, {0.508273f, 0.508273f, 0.508273f}, Vec3{0.f}, 51.2f}},
    {"black_plastic", {{0.f, 0.f, 0.f}, {0.01f, 0.01f, 0.01f}, {0.5f, 0.5f, 0.5f}, Vec3{0.f}, 32.f}},
    {"cyan_plastic", {{0.f, 0.1f, 0.06f}, {0.f, 0.509804f, 0.509804f}, {0.501961f, 0.501961f, 0.501961f}, Vec3{0.f}, 32.f}},
    {"green_plastic", {{0.f, 0.f, 0.f}, {0.1f, 0.35f, 0.1f}, {0.45f, 0.55f, 0.45f}, Vec3{0.f}, 32.f}},
    {"red_plastic", {{0.f, 0.f, 0.f}, {0.5f, 0.f, 0.f}, {0.7f, 0.6f, 0.6f}, Vec3{0.f}, 32.f}},
    {"white_plastic", {{0.f, 0.f, 0.f}, {0.55f, 0.55f, 0.55f}, {0.7f, 0.7f, 0.7f}, Vec3{0.f}, 32.f}},
    {"yellow_plastic", {{0.f, 0.f, 0.f}, {0.5f, 0.5f, 0.f}, {0.6f, 0.6f, 0.5f}, Vec3{0.f}, 32.f}},
    {"black_rubber", {{0.02f, 0.02f, 0.02f}, {0.01f, 0.01f, 0.01f}, {0.4f, 0.4f, 0.4f}, Vec3{0.f}, 10.f}},
    {"cyan_rubber", {{0.f, 0.05f, 0.05f}, {0.4f, 0.5f, 0.5f}, {0.04f, 0.7f, 0.7f}, Vec3{0.f}, 10.f}},
    {"green_rubber", {{0.f, 0.05f, 0.f}, {0.4f, 0.5f, 0.4f}, {0.04f, 0.7f, 0.04f}, Vec3{0.f}, 10.f}},
    {"red_rubber", {{0.05f, 0.f, 0.f}, {0.5f, 0.4f, 0.4f}, {0.7f, 0.04f, 0.04f}, Vec3{0.f}, 10.f}},
    {"white_rubber", {{0.05f, 0.05f, 0.05f}, {0.5f, 0.5f, 0.5f}, {0.7f, 0.7f, 0.7f}, Vec3{0.f}, 10.f}},
    {"yellow_rubber", {{0.05f, 0.05f, 0.f}, {0.5f, 0.5f, 0.4f}, {0.7f, 0.7f, 0.04f}, Vec3{0.f}, 10.f}},
    {"pewter", {{0.10588f, 0.058824f, 0.113725f}, {0.427451f, 0.470588f, 0.541176f}, {0.3333f, 0.3333f, 0.521569f}, Vec3{0.f}, 9.84615f}},
};
}  // namespace

const Material* find_material(std::string_view name) {
    for (const auto& e : material_table)
        if (name == e.name) return &e.m;
    return nullptr;
}

std::vector<std::string> material_names() {
    std::vector<std::string> r;
    for (const auto& e : material_table) r.push_back(e.name);
    return r;
}

namespace {

struct Context {
    std::string source;            // prefix of every message
    std::filesystem::path dir;     // relative file names are resolved against it
    std::string resolve(const std::string& name) const {
        std::filesystem::path p(name);
        return (p.is_absolute() ? p : dir / p).string();
    }
};

[[noreturn]] void fail(const Context& ctx, const std::string& path, const std::string& problem) {
    throw Error(ctx.source + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + problem);
}

std::string type_name(const json& j) {
    if (j.is_number()) return "a number";
    if (j.is_string()) return "a string";
    if (j.is_boolean()) return "a boolean";
    if (j.is_array()) return "an array";
    if (j.is_object()) return "an object";
    return "null";
}

// One JSON object being read. Keys asked for become known; finish() rejects the others.
class Fields {
  public:
    Fields(const Context& ctx, const json& j, std::string path) : ctx_(ctx), j_(j), path_(std::move(path)) {
        if (!j.is_object()) fail(ctx_, path_, "expected an object, got " + type_name(j));
    }
    ~Fields() = default;

    const Context& ctx() const { return ctx_; }
    const std::string& path() const { return path_; }
    std::string path(std::string_view key) const {
        return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
    }
    const json* get(std::string_view key) {
        known_.insert(std::string(key));
        auto it = j_.find(std::string(key));
        return it == j_.end() ? nullptr : &*it;
    }
    bool has(std::string_view key) {
        known_.insert(std::string(key));
        return j_.contains(std::string(key));
    }
    [[noreturn]] void fail_at(std::string_view key, const std::string& problem) const {
        fail(ctx_, path(key), problem);
    }

    double number(std::string_view key, double def, double lo = -HUGE_VAL, double hi = HUGE_VAL) {
        const json* v = get(key);
        if (!v) return def;
        return number_value(*v, path(key), lo, hi);
    }
    double required_number(std::string_view key, double lo = -HUGE_VAL, double hi = HUGE_VAL) {
        if (!has(key)) fail(ctx_, path_, "missing required key '" + std::string(key) + "'");
        return number(key, 0, lo, hi);
    }
    int integer(std::string_view key, int def, int lo, int hi) {
        const json* v = get(key);
        if (!v) return def;
        if (!v->is_number_integer()) fail_at(key, "expected an integer, got " + describe(*v));
        if (v->is_number_unsigned() && v->get<unsigned long long>() > (unsigned long long)hi)
            fail_at(key, v->dump() + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        long long x = v->get<long long>();
        if (x < lo || x > hi)
            fail_at(key, std::to_string(x) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return int(x);
    }
    bool boolean(std::string_view key, bool def) {
        const json* v = get(key);
        if (!v) return def;
        if (!v->is_boolean()) fail_at(key, "expected true or false, got " + describe(*v));
        return v->get<bool>();
    }
    std::string string(std::string_view key, const std::string& def) {
        const json* v = get(key);
        if (!v) return def;
        if (!v->is_string()) fail_at(key, "expected a string, got " + describe(*v));
        return v->get<std::string>();
    }
    // One of a fixed set of words; the error lists them and suggests the closest.
    template <class E>
    E choice(std::string_view key, E def, const std::vector<std::pair<std::string, E>>& options) {
        const json* v = get(key);
        if (!v) return def;
        return choice_value(*v, path(key), options);
    }
    template <class E>
    E choice_value(const json& v, const std::string& p, const std::vector<std::pair<std::string, E>>& options) const {
        if (!v.is_string()) fail(ctx_, p, "expected a string, got " + describe(v));
        std::string s = v.get<std::string>();
        std::vector<std::string> names;
        for (const auto& [n, e] : options) {
            if (n == s) return e;
            names.push_back(n);
        }
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        fail(ctx_, p, "unknown value '" + s + "'" + parenthesized(did_you_mean(s, names)) + "; expected one of " + list);
    }
    // n numbers (a JSON array), or `def` when absent.
    std::vector<double> numbers(std::string_view key, std::size_t min_n, std::size_t max_n) {
        const json* v = get(key);
        if (!v) return {};
        return numbers_value(*v, path(key), min_n, max_n);
    }
    Vec3 vec3(std::string_view key, Vec3 def) {
        auto n = numbers(key, 3, 3);
        return n.empty() ? def : Vec3{float(n[0]), float(n[1]), float(n[2])};
    }
    // A colour: [r, g, b] (alpha 1) or [r, g, b, a].
    Vec4 color(std::string_view key, Vec4 def) {
        auto n = numbers(key, 3, 4);
        if (n.empty()) return def;
        return {float(n[0]), float(n[1]), float(n[2]), n.size() == 4 ? float(n[3]) : 1.f};
    }
    Vec3 rgb(std::string_view key, Vec3 def) {
        auto n = numbers(key, 3, 3);
        return n.empty() ? def : Vec3{float(n[0]), float(n[1]), float(n[2])};
    }

    double number_value(const json& v, const std::string& p, double lo, double hi) const {
        if (!v.is_number()) fail(ctx_, p, "expected a number, got " + describe(v));
        double x = v.get<double>();
        // Every number is used as a float: one beyond float's range would become infinite.
        lo = std::max(lo, -double(FLT_MAX)), hi = std::min(hi, double(FLT_MAX));
        if (!std::isfinite(x) || x < lo || x > hi) {
            std::ostringstream os;
            os << x << " is out of range [" << lo << ", " << hi << "]";
            fail(ctx_, p, os.str());
        }
        return x;
    }
    std::vector<double> numbers_value(const json& v, const std::string& p, std::size_t min_n, std::size_t max_n) const {
        if (!v.is_array() || v.size() < min_n || v.size() > max_n) {
            std::string want = min_n == max_n ? std::to_string(min_n) : std::to_string(min_n) + " to " + std::to_string(max_n);
            fail(ctx_, p, "expected an array of " + want + " numbers, got " + describe(v));
        }
        std::vector<double> r;
        for (std::size_t i = 0; i < v.size(); ++i)
            r.push_back(number_value(v[i], p + "[" + std::to_string(i) + "]", -HUGE_VAL, HUGE_VAL));
        return r;
    }

    // Any key not asked for is a mistake: say which, and what it probably should be.
    void finish() {
        get("comment");  // a free-text note allowed in every object (JSON has no comments)
        std::vector<std::string> known(known_.begin(), known_.end());
        for (auto it = j_.begin(); it != j_.end(); ++it)
            if (!known_.count(it.key()))
                fail(ctx_, path(it.key()), "unknown key '" + it.key() + "'" + parenthesized(did_you_mean(it.key(), known)));
    }

    static std::string describe(const json& v) {
        std::string s = v.dump();
        if (s.size() > 40) s = s.substr(0, 37) + "...";
        return type_name(v) + " " + s;
    }

  private:
    const Context& ctx_;
    const json& j_;
    std::string path_;
    std::set<std::string> known_;
};

// The slices and stacks of a sphere or cylinder, each within its limit and so is their product:
// what the shape costs to build and draw.
std::pair<int, int> tessellation(Fields& f, int slices_default, int slices_min, int stacks_default, int stacks_min) {
    int slices = f.integer("slices", slices_default, slices_min, limits::max_slices);
    int stacks = f.integer("stacks", stacks_default, stacks_min, limits::max_stacks);
    if ((long long)slices * stacks > limits::max_tessellation)
        f.fail_at("stacks", std::to_string(slices) + " slices x " + std::to_string(stacks) + " stacks is more than " +
                                std::to_string(limits::max_tessellation) + " facets (more than any frame shows)");
    return {slices, stacks};
}

// A transform list [{"translate":[..]}, {"rotate":[deg,x,y,z]}, {"scale":[..] or s}], applied
// in order like the GL calls: M = M1 * M2 * ..., so the last one acts on the vertex first.
Mat4 read_transform(Fields& f, std::string_view key, bool texture) {
    const json* v = f.get(key);
    Mat4 m = Mat4::identity();
    if (!v) return m;
    std::string p = f.path(key);
    if (!v->is_array()) fail(f.ctx(), p, "expected an array of {\"translate\"|\"rotate\"|\"scale\": ...}, got " + Fields::describe(*v));
    for (std::size_t i = 0; i < v->size(); ++i) {
        std::string pi = p + "[" + std::to_string(i) + "]";
        const json& step = (*v)[i];
        if (!step.is_object() || step.size() != 1)
            fail(f.ctx(), pi, "expected an object with one key: translate, rotate or scale");
        std::string op = step.begin().key();
        const json& a = step.begin().value();
        std::string pa = pi + "." + op;
        if (op == "translate") {
            auto n = f.numbers_value(a, pa, texture ? 2 : 3, 3);
            m = m * translate({float(n[0]), float(n[1]), n.size() > 2 ? float(n[2]) : 0.f});
        } else if (op == "rotate") {
            // A texture rotation is usually in the s,t plane: [deg] means about z.
            auto n = f.numbers_value(a, pa, texture ? 1 : 4, 4);
            if (n.size() != 1 && n.size() != 4) fail(f.ctx(), pa, "expected [angle_deg] or [angle_deg, x, y, z]");
            Vec3 axis = n.size() == 4 ? Vec3{float(n[1]), float(n[2]), float(n[3])} : Vec3{0, 0, 1};
            if (length(axis) == 0) fail(f.ctx(), pa, "the rotation axis is zero");
            m = m * rotate(float(n[0]), axis);
        } else if (op == "scale") {
            if (a.is_number()) {
                float s = float(f.number_value(a, pa, -HUGE_VAL, HUGE_VAL));
                m = m * scale(Vec3{s, s, texture ? 1.f : s});
            } else {
                auto n = f.numbers_value(a, pa, texture ? 2 : 3, 3);
                m = m * scale({float(n[0]), float(n[1]), n.size() > 2 ? float(n[2]) : 1.f});
            }
        } else {
            fail(f.ctx(), pi, "unknown transform '" + op + "'" + parenthesized(did_you_mean(op, {"translate", "rotate", "scale"})));
        }
    }
    return m;
}

Mat4 read_matrix(Fields& f, std::string_view key) {
    // 16 numbers, row by row as the matrix is written on paper (not OpenGL's column order).
    auto n = f.numbers(key, 16, 16);
    Mat4 m;
    for (int i = 0; i < 16; ++i) m.m[i / 4][i % 4] = float(n[i]);
    return m;
}

Camera read_camera(Fields& top, int width, int height) {
    Camera cam;
    cam.projection = perspective(60.f, float(width) / float(height), 0.1f, 100.f);
    const json* v = top.get("camera");
    if (!v) return cam;
    Fields f(top.ctx(), *v, top.path("camera"));
    bool persp = f.has("perspective"), orth = f.has("ortho");
    if (persp && orth) f.fail_at("ortho", "a camera is either perspective or ortho, not both");
    if (persp) {
        Fields p(f.ctx(), *f.get("perspective"), f.path("perspective"));
        float fovy = float(p.number("fovy", 60, 1e-3, 179.999));
        float aspect = float(p.number("aspect", double(width) / height, 1e-6));
        float n = float(p.number("near", 0.1, 1e-9));
        float fa = float(p.number("far", 100, 1e-9));
        if (fa <= n) p.fail_at("far", "far must be greater than near");
        p.finish();
        cam.projection = perspective(fovy, aspect, n, fa);
    } else if (orth) {
        Fields o(f.ctx(), *f.get("ortho"), f.path("ortho"));
        float l = float(o.required_number("left")), r = float(o.required_number("right"));
        float b = float(o.required_number("bottom")), t = float(o.required_number("top"));
        float n = float(o.number("near", -1)), fa = float(o.number("far", 1));
        if (r == l) o.fail_at("right", "right must differ from left");
        if (t == b) o.fail_at("top", "top must differ from bottom");
        if (fa == n) o.fail_at("far", "far must differ from near");
        o.finish();
        cam.orthographic = true;
        cam.projection = ortho(l, r, b, t, n, fa);
    }
    bool la = f.has("lookat"), vm = f.has("view");
    if (la && vm) f.fail_at("view", "give either lookat or view, not both");
    if (la) {
        Fields l(f.ctx(), *f.get("lookat"), f.path("lookat"));
        Vec3 eye = l.vec3("eye", {0, 0, 0}), at = l.vec3("at", {0, 0, -1}), up = l.vec3("up", {0, 1, 0});
        if (length(at - eye) == 0) l.fail_at("at", "eye and at are the same point");
        if (length(cross(at - eye, up)) == 0) l.fail_at("up", "up is parallel to the viewing direction");
        l.finish();
        cam.view = look_at(eye, at, up);
    } else if (vm) {
        cam.view = read_matrix(f, "view");
        // inverse() answers a singular matrix with the zero matrix.
        Mat4 inv = inverse(cam.view);
        bool singular = true;
        for (const auto& row : inv.m)
            for (float x : row) singular &= x == 0.f;
        if (singular) f.fail_at("view", "the view matrix is singular");
    }
    f.finish();
    return cam;
}

Material read_material(Fields& obj) {
    const json* v = obj.get("material");
    Material m;
    if (!v) return m;
    std::string p = obj.path("material");
    auto named = [&](const std::string& name, const std::string& where) {
        const Material* t = find_material(name);
        if (!t) fail(obj.ctx(), where, "unknown material '" + name + "'" + parenthesized(did_you_mean(name, material_names())));
        return *t;
    };
    if (v->is_string()) return named(v->get<std::string>(), p);
    Fields f(obj.ctx(), *v, p);
    if (f.has("name")) m = named(f.string("name", ""), f.path("name"));
    m.ambient = f.rgb("ambient", m.ambient);
    m.diffuse = f.rgb("diffuse", m.diffuse);
    m.specular = f.rgb("specular", m.specular);
    m.emissive = f.rgb("emissive", m.emissive);
    m.shininess = float(f.number("shininess", m.shininess, 0, 128));
    f.finish();
    return m;
}

std::shared_ptr<const Texture> read_texture(Fields& obj) {
    const json* v = obj.get("texture");
    if (!v) return nullptr;
    Fields f(obj.ctx(), *v, obj.path("texture"));
    auto tex = std::make_shared<Texture>();
    bool checker = f.has("checker"), file = f.has("file");
    if (checker == file) fail(f.ctx(), f.path(), "a texture needs exactly one of 'checker' or 'file'");
    MipLevel base;
    if (checker) {
        Fields c(f.ctx(), *f.get("checker"), f.path("checker"));
        int checks = c.integer("checks", 8, 1, limits::max_checker_checks);
        int size = c.integer("size", 64, 1, limits::max_checker_side);
        Vec4 a{1, 1, 1, 1}, b{0, 0, 0, 1};
        if (const json* cv = c.get("colors")) {
            std::string cp = c.path("colors");
            if (!cv->is_array() || cv->size() != 2) fail(c.ctx(), cp, "expected two colours [[r,g,b(,a)], [r,g,b(,a)]]");
            auto n0 = c.numbers_value((*cv)[0], cp + "[0]", 3, 4), n1 = c.numbers_value((*cv)[1], cp + "[1]", 3, 4);
            a = {float(n0[0]), float(n0[1]), float(n0[2]), n0.size() == 4 ? float(n0[3]) : 1.f};
            b = {float(n1[0]), float(n1[1]), float(n1[2]), n1.size() == 4 ? float(n1[3]) : 1.f};
        }
        c.finish();
        base = make_checker(size, checks, a, b);
    } else {
        std::string name = f.string("file", "");
        base = load_texture_level(f.ctx().resolve(name));
    }
    auto wrap_opts = std::vector<std::pair<std::string, Wrap>>{
        {"repeat", Wrap::Repeat}, {"clamp_to_edge", Wrap::ClampToEdge}, {"clamp_to_border", Wrap::ClampToBorder}};
    if (const json* w = f.get("wrap")) {
        if (w->is_array()) {
            if (w->size() != 2) f.fail_at("wrap", "expected a wrap mode or [s_mode, t_mode]");
            tex->wrap_s = f.choice_value((*w)[0], f.path("wrap") + "[0]", wrap_opts);
            tex->wrap_t = f.choice_value((*w)[1], f.path("wrap") + "[1]", wrap_opts);
        } else {
            tex->wrap_s = tex->wrap_t = f.choice_value(*w, f.path("wrap"), wrap_opts);
        }
    }
    Vec4 border = f.color("border_color", {0, 0, 0, 0});
    tex->border = {border.x * border.w, border.y * border.w, border.z * border.w, border.w};
    auto filters = std::vector<std::pair<std::string, Filter>>{
        {"nearest", Filter::Nearest}, {"linear", Filter::Linear},
        {"nearest_mipmap_nearest", Filter::NearestMipmapNearest}, {"linear_mipmap_nearest", Filter::LinearMipmapNearest},
        {"nearest_mipmap_linear", Filter::NearestMipmapLinear}, {"linear_mipmap_linear", Filter::LinearMipmapLinear}};
    tex->min_filter = f.choice("min_filter", Filter::LinearMipmapLinear, filters);
    tex->mag_filter = f.choice("mag_filter", Filter::Linear, std::vector<std::pair<std::string, Filter>>{
                                                                 {"nearest", Filter::Nearest}, {"linear", Filter::Linear}});
    tex->env = f.choice("mode", TexEnv::Modulate, std::vector<std::pair<std::string, TexEnv>>{
        {"replace", TexEnv::Replace}, {"modulate", TexEnv::Modulate}, {"decal", TexEnv::Decal}, {"blend", TexEnv::Blend}});
    tex->env_color = f.rgb("blend_color", {0, 0, 0});
    tex->matrix = read_transform(f, "transform", true);
    f.finish();
    tex->has_alpha = false;
    for (std::size_t i = 3; i < base.rgba.size(); i += 4)
        if (base.rgba[i] < 1.f) tex->has_alpha = true;
    tex->levels = build_mipmaps(std::move(base));
    return tex;
}

ShadowSettings read_shadow(Fields& lf, const Mat4& to_world) {
    ShadowSettings s;
    const json* v = lf.get("shadow");
    if (!v) return s;
    if (v->is_boolean()) {
        s.enabled = v->get<bool>();
        return s;
    }
    Fields f(lf.ctx(), *v, lf.path("shadow"));
    s.enabled = f.boolean("enabled", true);
    s.size = f.integer("size", 1024, 1, limits::max_shadow_map_side);
    s.fov = float(f.number("fov", 0, 0, 179));
    if (f.has("frustum")) {
        auto n = f.numbers("frustum", 4, 4);
        s.has_frustum = true;
        for (int i = 0; i < 4; ++i) s.frustum[i] = float(n[i]);
        if (n[0] == n[1] || n[2] == n[3]) f.fail_at("frustum", "left/right and bottom/top must differ");
    }
    s.near = float(f.number("near", 0, 0));
    s.far = float(f.number("far", 0, 0));
    if (s.far != 0 && s.far <= s.near) f.fail_at("far", "far must be greater than near");
    if (f.has("bias")) {
        auto n = f.numbers("bias", 2, 2);
        s.bias_factor = float(n[0]);
        s.bias_units = float(n[1]);
    }
    s.pcf = f.integer("pcf", 1, 1, 15);
    s.linear = f.choice("filter", false, std::vector<std::pair<std::string, bool>>{{"nearest", false}, {"linear", true}});
    // The light's view, as a GL program's gluLookAt for it: in the light's `space`.
    s.has_at = f.has("at"), s.has_up = f.has("up");
    s.at_world = to_world.point(f.vec3("at", {0, 0, 0}));
    s.up_world = to_world.vector(f.vec3("up", {0, 1, 0}));
    if (s.has_up && length(s.up_world) == 0) f.fail_at("up", "the up vector is zero");
    f.finish();
    return s;
}

Light read_light(const Fields& parent, const json& j, const std::string& path, std::size_t index, const Mat4& view) {
    Fields f(parent.ctx(), j, path);
    Light l;
    l.name = f.string("name", "light" + std::to_string(index));
    l.type = f.choice("type", LightType::Point, std::vector<std::pair<std::string, LightType>>{
        {"directional", LightType::Directional}, {"point", LightType::Point}, {"spot", LightType::Spot}});
    bool eye = f.choice("space", false, std::vector<std::pair<std::string, bool>>{{"world", false}, {"eye", true}});
    Mat4 to_world = eye ? inverse(view) : Mat4::identity();
    Mat4 to_eye = eye ? Mat4::identity() : view;
    if (l.type == LightType::Directional) {
        if (!f.has("direction")) fail(f.ctx(), path, "a directional light needs 'direction' (towards the light)");
        Vec3 d = f.vec3("direction", {0, 0, 1});
        if (length(d) == 0) f.fail_at("direction", "the direction is zero");
        l.direction_world = normalize(to_world.vector(d));
        l.direction_eye = normalize(to_eye.vector(d));
    } else {
        if (!f.has("position")) fail(f.ctx(), path, "a " + std::string(l.type == LightType::Spot ? "spot" : "point") + " light needs 'position'");
        Vec3 p = f.vec3("position", {});
        l.position_world = to_world.point(p);
        l.position_eye = to_eye.point(p);
        l.k0 = 1;
        if (f.has("attenuation")) {
            auto n = f.numbers("attenuation", 3, 3);
            l.k0 = float(n[0]), l.k1 = float(n[1]), l.k2 = float(n[2]);
            if (l.k0 < 0 || l.k1 < 0 || l.k2 < 0 || l.k0 + l.k1 + l.k2 == 0)
                f.fail_at("attenuation", "k0, k1, k2 must be non-negative and not all zero");
        }
    }
    if (l.type == LightType::Spot) {
        if (!f.has("direction")) fail(f.ctx(), path, "a spot light needs 'direction' (where it shines)");
        Vec3 d = f.vec3("direction", {0, 0, -1});
        if (length(d) == 0) f.fail_at("direction", "the direction is zero");
        l.direction_world = normalize(to_world.vector(d));
        l.direction_eye = normalize(to_eye.vector(d));
        l.cutoff = float(f.number("cutoff", 45, 0, 90));
        l.exponent = float(f.number("exponent", 0, 0, 128));
        l.cos_cutoff = float(std::cos(double(l.cutoff) * 3.14159265358979323846 / 180.0));
    }
    l.ambient = f.rgb("ambient", {0, 0, 0});
    l.diffuse = f.rgb("diffuse", {1, 1, 1});
    l.specular = f.rgb("specular", {1, 1, 1});
    l.shadow = read_shadow(f, to_world);
    if (l.type != LightType::Point && l.shadow.has_at)
        fail(f.ctx(), f.path("shadow") + ".at", "only a point light's shadow takes 'at' (a spot's map looks along its direction)");
    if (l.shadow.has_at && length(l.shadow.at_world - l.position_world) == 0)
        fail(f.ctx(), f.path("shadow") + ".at", "'at' is the light's own position");
    if (l.shadow.has_up) {
        // The map's viewing direction where the scene fixes it; a point light without 'at'
        // looks at the scene's centre, known only when drawing (an up along it is ignored).
        Vec3 view_dir = l.type == LightType::Directional ? -l.direction_world
                        : l.type == LightType::Spot      ? l.direction_world
                        : l.shadow.has_at                ? l.shadow.at_world - l.position_world
                                                         : Vec3{0.f};
        if (length(view_dir) > 0 && length(cross(normalize(view_dir), normalize(l.shadow.up_world))) <= 1e-3f)
            fail(f.ctx(), f.path("shadow") + ".up", "up is parallel to the shadow map's viewing direction");
    }
    if (l.type == LightType::Directional && l.shadow.fov > 0)
        fail(f.ctx(), f.path("shadow") + ".fov", "a directional light's shadow is orthographic: give 'frustum', not 'fov'");
    if (l.type != LightType::Directional && l.shadow.has_frustum)
        fail(f.ctx(), f.path("shadow") + ".frustum", "only a directional light's shadow takes 'frustum' (point and spot take 'fov')");
    f.finish();
    return l;
}

// The shape `type` names: its mesh (or a line2d's segment), and whether it is closed.
// Returns whether the shape is lit unless the object says otherwise (2D shapes and stars
// are not).
bool read_shape(Fields& f, const std::string& type, Object& o) {
    const std::string& path = f.path();
    bool lit_default = true;
    Mesh mesh;
    if (type == "quad") {
        mesh = make_quad();
    } else if (type == "cube") {
        mesh = make_cube();
        o.closed = true;
    } else if (type == "sphere") {
        float r = float(f.number("radius", 1, 1e-9));
        auto [slices, stacks] = tessellation(f, 32, 3, 16, 2);
        mesh = make_sphere(r, slices, stacks);
        o.closed = true;
    } else if (type == "cylinder") {
        float base = float(f.number("base", 1, 0)), top = float(f.number("top", base, 0));
        float h = float(f.number("height", 1, 1e-9));
        if (base == 0 && top == 0) f.fail_at("top", "base and top radius are both zero");
        bool caps = f.boolean("caps", true);
        auto [slices, stacks] = tessellation(f, 32, 3, 1, 1);
        mesh = make_cylinder(base, top, h, slices, stacks, caps);
        o.closed = caps;
    } else if (type == "rect2d") {
        float l = float(f.required_number("left")), r = float(f.required_number("right"));
        float b = float(f.required_number("bottom")), t = float(f.required_number("top"));
        if (r <= l) f.fail_at("right", "right must be greater than left");
        if (t <= b) f.fail_at("top", "top must be greater than bottom");
        mesh = make_rect2d(l, r, b, t);
        lit_default = false;
    } else if (type == "line2d") {
        auto from = f.numbers("from", 2, 3), to = f.numbers("to", 2, 3);
        if (from.empty()) fail(f.ctx(), path, "missing required key 'from'");
        if (to.empty()) fail(f.ctx(), path, "missing required key 'to'");
        o.is_line2d = true;
        o.line_from = {float(from[0]), float(from[1]), from.size() > 2 ? float(from[2]) : 0.f};
        o.line_to = {float(to[0]), float(to[1]), to.size() > 2 ? float(to[2]) : 0.f};
        o.line_width = float(f.number("width", 1, 1e-3, 1e4));
        lit_default = false;
    } else if (type == "mesh") {
        if (!f.has("file")) fail(f.ctx(), path, "a mesh needs 'file' (an OBJ file)");
        mesh = load_obj(f.ctx().resolve(f.string("file", "")));
    } else if (type == "stars") {
        int count = f.integer("count", 500, 1, limits::max_stars);
        unsigned seed = unsigned(f.integer("seed", 1, 0, 1 << 30));
        float r = float(f.number("radius", 50, 1e-6)), s = float(f.number("size", 0.15, 1e-9));
        mesh = make_stars(count, seed, r, s, f.vec3("center", {0, 0, 0}));
        lit_default = false;
    } else {
        const std::vector<std::string> types{"quad", "cube", "sphere", "cylinder", "rect2d", "line2d", "mesh", "stars"};
        f.fail_at("type", "unknown object type '" + type + "'" + parenthesized(did_you_mean(type, types)));
    }
    o.mesh = std::make_shared<Mesh>(std::move(mesh));
    return lit_default;
}

// How an object looks: its material when lit, its colour when not, its opacity and texture.
void read_appearance(Fields& f, Object& o, bool lit_default) {
    o.material = read_material(f);
    o.lit = f.boolean("lit", lit_default);
    o.premultiplied = f.boolean("premultiplied", false);
    // A lit object's colour comes from its material: a colour there would be silently unused.
    if (o.lit && f.has("color"))
        f.fail_at("color", "only unlit objects take a color (set \"lit\": false, or give a material)");
    if (o.lit && o.premultiplied) f.fail_at("premultiplied", "only an unlit object's color can be premultiplied");
    if (!o.lit && f.has("material"))
        f.fail_at("material", "an unlit object has no material (remove it, or set \"lit\": true)");
    o.color = f.color("color", {1, 1, 1, 1});
    o.alpha = float(f.number("alpha", 1, 0, 1));
    o.texture = read_texture(f);
    if (o.premultiplied && o.texture && (o.texture->env == TexEnv::Decal || o.texture->env == TexEnv::Blend))
        f.fail_at("texture", "a premultiplied colour takes texture mode replace or modulate only");
}

// What an object inherits from the scene.
struct ObjectDefaults {
    bool depth_test = true, clamp_color = false;
    int frame_height = 0;  // for glScissor's y, counted from the bottom
};

const std::vector<std::pair<std::string, CompareFunc>>& compare_funcs() {
    static const std::vector<std::pair<std::string, CompareFunc>> v{
        {"never", CompareFunc::Never},     {"less", CompareFunc::Less},         {"equal", CompareFunc::Equal},
        {"lequal", CompareFunc::Lequal},   {"greater", CompareFunc::Greater},   {"notequal", CompareFunc::Notequal},
        {"gequal", CompareFunc::Gequal},   {"always", CompareFunc::Always}};
    return v;
}

StencilState read_stencil(Fields& obj) {
    Fields f(obj.ctx(), *obj.get("stencil"), obj.path("stencil"));
    const std::vector<std::pair<std::string, StencilOp>> ops{
        {"keep", StencilOp::Keep}, {"zero", StencilOp::Zero}, {"replace", StencilOp::Replace},
        {"incr", StencilOp::Incr}, {"incr_wrap", StencilOp::IncrWrap}, {"decr", StencilOp::Decr},
        {"decr_wrap", StencilOp::DecrWrap}, {"invert", StencilOp::Invert}};
    StencilState s;
    s.func = f.choice("func", CompareFunc::Always, compare_funcs());
    s.ref = f.integer("ref", 0, 0, 255);
    s.mask = std::uint8_t(f.integer("mask", 255, 0, 255));
    s.write_mask = std::uint8_t(f.integer("write_mask", 255, 0, 255));
    s.fail = f.choice("fail", StencilOp::Keep, ops);
    s.zfail = f.choice("zfail", StencilOp::Keep, ops);
    s.zpass = f.choice("zpass", StencilOp::Keep, ops);
    f.finish();
    return s;
}

// "blend": {"src", "dst", "src_alpha", "dst_alpha", "equation", "equation_alpha", "color"}.
BlendState read_blend(Fields& obj) {
    Fields f(obj.ctx(), *obj.get("blend"), obj.path("blend"));
    const std::vector<std::pair<std::string, BlendFactor>> factors{
        {"zero", BlendFactor::Zero}, {"one", BlendFactor::One}, {"src_color", BlendFactor::SrcColor},
        {"one_minus_src_color", BlendFactor::OneMinusSrcColor}, {"dst_color", BlendFactor::DstColor},
        {"one_minus_dst_color", BlendFactor::OneMinusDstColor}, {"src_alpha", BlendFactor::SrcAlpha},
        {"one_minus_src_alpha", BlendFactor::OneMinusSrcAlpha}, {"dst_alpha", BlendFactor::DstAlpha},
        {"one_minus_dst_alpha", BlendFactor::OneMinusDstAlpha}, {"constant_color", BlendFactor::ConstantColor},
        {"one_minus_constant_color", BlendFactor::OneMinusConstantColor},
        {"constant_alpha", BlendFactor::ConstantAlpha}, {"one_minus_constant_alpha", BlendFactor::OneMinusConstantAlpha},
        {"src_alpha_saturate", BlendFactor::SrcAlphaSaturate}};
    const std::vector<std::pair<std::string, BlendEquation>> equations{
        {"add", BlendEquation::Add}, {"subtract", BlendEquation::Subtract},
        {"reverse_subtract", BlendEquation::ReverseSubtract}, {"min", BlendEquation::Min}, {"max", BlendEquation::Max}};
    BlendState b;  // glBlendFunc's defaults: (ONE, ZERO), GL_FUNC_ADD
    b.src_rgb = f.choice("src", BlendFactor::One, factors);
    b.dst_rgb = f.choice("dst", BlendFactor::Zero, factors);
    b.src_alpha = f.choice("src_alpha", b.src_rgb, factors);
    b.dst_alpha = f.choice("dst_alpha", b.dst_rgb, factors);
    b.eq_rgb = f.choice("equation", BlendEquation::Add, equations);
    b.eq_alpha = f.choice("equation_alpha", b.eq_rgb, equations);
    b.color = f.color("color", {0, 0, 0, 0});
    f.finish();
    return b;
}

// GL's per-fragment state, when the object sets any of it (else null: drawn as before).
std::shared_ptr<const FragmentState> read_fragment_state(Fields& f, const Object& o, int frame_height) {
    bool any = false;
    for (const char* k : {"scissor", "alpha_func", "alpha_ref", "depth_func", "stencil", "blend"}) any |= f.has(k);
    if (!any) return nullptr;
    auto s = std::make_shared<FragmentState>();
    if (f.has("scissor")) {
        // glScissor(x, y, width, height): window pixels, y from the bottom row.
        auto n = f.numbers("scissor", 4, 4);
        for (double v : n)
            if (v != std::floor(v) || std::abs(v) > 1e6) f.fail_at("scissor", "expected 4 whole numbers [x, y, width, height]");
        if (n[2] < 0 || n[3] < 0) f.fail_at("scissor", "width and height must not be negative");
        s->scissor = true;
        s->scissor_box = {int(n[0]), frame_height - int(n[1] + n[3]), int(n[0] + n[2]), frame_height - int(n[1])};
    }
    s->alpha_func = f.choice("alpha_func", CompareFunc::Always, compare_funcs());
    s->alpha_ref = float(f.number("alpha_ref", 0, 0, 1));
    s->depth_test = o.depth_test;
    s->depth_func = f.choice("depth_func", CompareFunc::Less, compare_funcs());
    s->depth_write = o.depth_write;
    if (f.has("stencil")) {
        s->stencil_test = true;
        s->stencil = read_stencil(f);
    }
    const json* b = f.get("blend");
    if (b && b->is_boolean()) {
        s->blend = b->get<bool>();
    } else if (b) {
        s->blend = true;
        s->blending = read_blend(f);
    }
    if (!b || (b->is_boolean() && s->blend)) {
        // Not given (or `true`): comp's premultiplied over for what is transparent.
        s->blend = b ? true : o.transparent;
        s->blending.dst_rgb = s->blending.dst_alpha = BlendFactor::OneMinusSrcAlpha;
        s->straight_source = false;
    } else {
        s->straight_source = !o.premultiplied;
    }
    return s;
}

Object read_object(const Fields& parent, const json& j, const std::string& path, std::size_t index,
                   const ObjectDefaults& defaults) {
    Fields f(parent.ctx(), j, path);
    Object o;
    o.name = f.string("name", "object" + std::to_string(index));
    if (!f.has("type")) fail(f.ctx(), path, "missing required key 'type'");
    bool lit_default = read_shape(f, f.string("type", ""), o);
    o.model = read_transform(f, "transform", false);
    read_appearance(f, o, lit_default);
    o.shading = f.choice("shading", Shading::Phong, std::vector<std::pair<std::string, Shading>>{
        {"flat", Shading::Flat}, {"gouraud", Shading::Gouraud}, {"phong", Shading::Phong}});
    o.cull = f.choice("cull", Cull::None, std::vector<std::pair<std::string, Cull>>{
        {"none", Cull::None}, {"back", Cull::Back}, {"front", Cull::Front}});
    o.cast_shadows = f.boolean("cast_shadows", true);
    o.receive_shadows = f.boolean("receive_shadows", true);
    o.depth_test = f.boolean("depth_test", defaults.depth_test);
    o.closed = f.boolean("closed", o.closed);
    o.clamp_color = f.boolean("clamp_color", defaults.clamp_color);
    // Transparent: anything whose fragments can have alpha < 1 needs blending.
    bool tex_alpha = o.texture && o.texture->has_alpha && o.texture->env != TexEnv::Decal;
    o.transparent = o.alpha < 1.f || (!o.lit && o.color.w < 1.f) || tex_alpha;
    // Transparent objects test depth against what is behind them but do not hide each other.
    o.depth_write = f.boolean("depth_write", !o.transparent);
    o.fragment = read_fragment_state(f, o, defaults.frame_height);
    f.finish();
    return o;
}

}  // namespace

std::shared_ptr<const Scene> parse_scene(const std::string& json_text, const std::string& source_name) {
    Context ctx{source_name, std::filesystem::path(source_name).parent_path()};
    json j = parse_scene_json(json_text, source_name);
    auto scene = std::make_shared<Scene>();
    scene->source = source_name;
    Fields top(ctx, j, "");
    if (const json* im = top.get("image")) {
        Fields f(ctx, *im, "image");
        scene->width = f.integer("width", 256, 1, limits::max_frame_side);
        scene->height = f.integer("height", 256, 1, limits::max_frame_side);
        f.finish();
    }
    scene->samples = top.integer("samples", 1, 1, limits::max_frame_samples);
    scene->camera = read_camera(top, scene->width, scene->height);
    scene->global_ambient = top.rgb("ambient", {0.2f, 0.2f, 0.2f});
    scene->transparency = top.choice("transparency", Transparency::Sorted, std::vector<std::pair<std::string, Transparency>>{
        {"sorted", Transparency::Sorted}, {"order_independent", Transparency::OrderIndependent}});
    bool depth_test = top.boolean("depth_test", true);
    bool clamp_color = top.boolean("clamp_color", false);
    scene->dither = top.boolean("dither", false);
    scene->shadow_matte = top.choice("shadow_matte", ShadowMatte::Luminance, std::vector<std::pair<std::string, ShadowMatte>>{
        {"luminance", ShadowMatte::Luminance}, {"coverage", ShadowMatte::Coverage}});
    if (const json* fg = top.get("fog")) {
        Fields f(ctx, *fg, "fog");
        scene->fog.mode = f.choice("mode", FogMode::Linear, std::vector<std::pair<std::string, FogMode>>{
            {"none", FogMode::None}, {"linear", FogMode::Linear}, {"exp", FogMode::Exp}, {"exp2", FogMode::Exp2}});
        scene->fog.color = f.rgb("color", {0, 0, 0});
        scene->fog.start = float(f.number("start", 0));
        scene->fog.end = float(f.number("end", 1));
        scene->fog.density = float(f.number("density", 1, 0));
        if (scene->fog.mode == FogMode::Linear && scene->fog.end == scene->fog.start)
            f.fail_at("end", "linear fog needs end != start");
        f.finish();
    }
    if (const json* ls = top.get("lights")) {
        if (!ls->is_array()) top.fail_at("lights", "expected an array of lights");
        if (ls->size() > std::size_t(max_lights))
            top.fail_at("lights", std::to_string(ls->size()) + " lights; at most " + std::to_string(max_lights) + " (GL_MAX_LIGHTS)");
        for (std::size_t i = 0; i < ls->size(); ++i) {
            std::string p = "lights[" + std::to_string(i) + "]";
            scene->lights.push_back(read_light(top, (*ls)[i], p, i, scene->camera.view));
            for (std::size_t k = 0; k < i; ++k)
                if (scene->lights[k].name == scene->lights[i].name)
                    fail(ctx, p + ".name", "duplicate light name '" + scene->lights[i].name + "'");
        }
    }
    const json* os = top.get("objects");
    if (!os) fail(ctx, "", "missing required key 'objects'");
    if (!os->is_array()) top.fail_at("objects", "expected an array of objects");
    if (os->size() > limits::max_objects)
        top.fail_at("objects", std::to_string(os->size()) + " objects; at most " + std::to_string(limits::max_objects));
    std::unordered_set<std::string> object_names;
    std::size_t triangles = 0;
    for (std::size_t i = 0; i < os->size(); ++i) {
        std::string p = "objects[" + std::to_string(i) + "]";
        scene->objects.push_back(read_object(top, (*os)[i], p, i, {depth_test, clamp_color, scene->height}));
        if (!object_names.insert(scene->objects[i].name).second)
            fail(ctx, p + ".name", "duplicate object name '" + scene->objects[i].name + "'");
        triangles += scene->objects[i].mesh->triangles.size();
        if (triangles > limits::max_scene_triangles())
            fail(ctx, p, "the scene has more than " + std::to_string(limits::max_scene_triangles()) +
                             " triangles (raise the limit with COMP_MAX_TRIANGLES)");
        if (scene->objects[i].is_line2d && !scene->camera.orthographic)
            fail(ctx, p + ".type", "line2d needs an ortho camera (its width is in pixels)");
    }
    top.finish();
    return scene;
}

std::shared_ptr<const Scene> load_scene(const std::string& path) {
    return parse_scene(read_file(path, limits::max_scene_file_bytes, "scene file"), path);
}

comp::Box scene_display(const Scene& scene) { return {0, 0, scene.width, scene.height}; }

bool scene_dithers(const Scene& scene) { return scene.dither; }

std::vector<std::string> object_names(const Scene& scene) {
    std::vector<std::string> r;
    for (const auto& o : scene.objects) r.push_back(o.name);
    return r;
}

std::vector<std::string> light_names(const Scene& scene) {
    std::vector<std::string> r;
    for (const auto& l : scene.lights) r.push_back(l.name);
    return r;
}

}  // namespace comp::raster

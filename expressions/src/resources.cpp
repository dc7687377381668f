// comp::expr — the files and renders a script reads: frame patterns in file names, paths
// relative to the script, and the scene, load and render caches kept across frames.
#include "resources.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "comp/deep.h"
#include "comp/io.h"
#include "comp/suggest.h"

namespace comp::expr {

std::string expand_frame(std::string_view pattern, int frame) {
    std::string out;
    for (std::size_t i = 0; i < pattern.size();) {
        if (pattern[i] == '#') {
            std::size_t j = i;
            while (j < pattern.size() && pattern[j] == '#') ++j;
            std::string digits = std::to_string(frame < 0 ? -frame : frame);
            if (digits.size() < j - i) digits.insert(0, j - i - digits.size(), '0');
            out += (frame < 0 ? "-" : "") + digits;
            i = j;
            continue;
        }
        if (pattern[i] == '%') {
            // %d or %0Nd (N: one or two digits)
            std::size_t j = i + 1;
            int width = 0;
            if (j < pattern.size() && pattern[j] == '0') {
                ++j;
                std::size_t start = j;
                while (j < pattern.size() && j - start < 2 && std::isdigit(static_cast<unsigned char>(pattern[j])))
                    width = width * 10 + (pattern[j++] - '0');
                if (j == start) width = 0;
            }
            if (j < pattern.size() && pattern[j] == 'd') {
                std::string digits = std::to_string(frame < 0 ? -frame : frame);
                if (int(digits.size()) < width) digits.insert(0, std::size_t(width) - digits.size(), '0');
                out += (frame < 0 ? "-" : "") + digits;
                i = j + 1;
                continue;
            }
        }
        out += pattern[i++];
    }
    return out;
}

bool has_frame_pattern(std::string_view path) { return expand_frame(path, 1) != expand_frame(path, 2); }

namespace detail {

Resources::Resources(const Script& script, const EvaluateOptions& options) : script_(script), options_(options) {}

std::string Resources::resolve(const std::string& path) const {
    if (script_.base_dir.empty() || std::filesystem::path(path).is_absolute()) return path;
    return (std::filesystem::path(script_.base_dir) / path).string();
}

std::vector<std::string> Resources::strings(ExprId list) const {
    std::vector<std::string> out;
    if (list < 0) return out;
    for (ExprId item : script_.ast.at(list).children) out.push_back(text(item));
    return out;
}

void Resources::start_frame() {
    reports_.clear();
    kept_.clear();
    kept_deep_.clear();
    for (auto it = loads_.begin(); it != loads_.end();) it = it->second.per_frame ? loads_.erase(it) : std::next(it);
    for (auto it = deep_loads_.begin(); it != deep_loads_.end();)
        it = it->second.per_frame ? deep_loads_.erase(it) : std::next(it);
}

const Image& Resources::load(ExprId call, int frame, const std::string& statement) {
    const Arguments& args = script_.checked.at(call).args;
    const std::string& pattern = text(args.path);
    std::string path = resolve(expand_frame(pattern, frame));
    std::string cs;
    if (auto it = options_.colorspaces.find(statement); it != options_.colorspaces.end())
        cs = it->second;
    else if (args.colorspace >= 0)
        cs = text(args.colorspace);
    ReadOptions ro;
    ro.colorspace = cs;
    if (args.layer >= 0) ro.layer = text(args.layer);
    if (args.part >= 0) ro.part = text(args.part);
    auto key = std::make_pair(path, ro.colorspace + '\n' + ro.layer + '\n' + ro.part);
    auto it = loads_.find(key);
    if (it == loads_.end()) {
        ReadReport report;
        Image image = read(path, ro, report);
        it = loads_.emplace(key, Loaded{std::move(image), has_frame_pattern(pattern), std::move(report)}).first;
        ++stats_.files_read;
    }
    reports_.push_back(it->second.report);
    return it->second.image;
}

const DeepImage& Resources::load_deep(ExprId call, int frame) {
    const std::string& pattern = text(script_.checked.at(call).args.path);
    const std::string path = resolve(expand_frame(pattern, frame));
    auto it = deep_loads_.find(path);
    if (it == deep_loads_.end()) {
        ReadReport report;
        DeepImage image = read_deep(path, report);
        it = deep_loads_.emplace(path, LoadedDeep{std::move(image), has_frame_pattern(pattern), std::move(report)}).first;
        ++stats_.files_read;
    }
    reports_.push_back(it->second.report);
    return it->second.image;
}

const Image& Resources::keep(Image image) { return kept_.emplace_back(std::move(image)); }
const DeepImage& Resources::keep(DeepImage image) { return kept_deep_.emplace_back(std::move(image)); }

const Image& Resources::render_now(ExprId call) {
    PlannedRender& r = plan_render(call);
    if (!r.drawn) {
        r.image = r.plan.draw();
        r.drawn = true;
        ++stats_.renders;
    }
    return r.image;
}

const DeepImage& Resources::render_deep(ExprId call) {
    PlannedRender& r = plan_render(call);
    if (!r.deep_drawn) {
        r.deep = r.plan.draw_deep();
        r.deep_drawn = true;
        ++stats_.renders;
    }
    return r.deep;
}

const raster::Scene& Resources::scene(const std::string& path) {
    auto& scene = scenes_[path];
    if (!scene) {
        scene = raster::load_scene(path);
        ++stats_.scenes_loaded;
    }
    return *scene;
}

// objects= and lights= name things in the scene: an unknown one is a script error,
// pointed at in the script, with the closest name the scene has.
void Resources::check_names(ExprId call) {
    const Arguments& args = script_.checked.at(call).args;
    const raster::Scene& sc = scene(resolve(text(args.path)));
    std::vector<Diagnostic> problems;
    for (const char* key : {"objects", "lights"}) {
        bool objects = std::string(key) == "objects";
        ExprId list = objects ? args.objects : args.lights;
        if (list < 0) continue;
        std::vector<std::string> names = objects ? raster::object_names(sc) : raster::light_names(sc);
        for (ExprId item : script_.ast.at(list).children) {
            const std::string& n = text(item);
            if (std::find(names.begin(), names.end(), n) != names.end()) continue;
            std::string note = did_you_mean(n, names);
            if (note.empty()) {
                note = std::string("the scene's ") + key + ":";
                for (const auto& m : names) note += " " + m;
            }
            problems.push_back(make_diagnostic(script_.source, Code::BadArgumentValue, script_.ast.at(item).range,
                                               std::string("the scene has no ") + (objects ? "object" : "light") +
                                                   " named \"" + n + "\"",
                                               note));
        }
    }
    if (!problems.empty()) throw ScriptError(format(problems, script_.source), problems);
}

void Resources::check_scenes() {
    for (ExprId call : script_.checked.live_calls)
        if (script_.checked.at(call).function->kind == FunctionKind::Render) check_names(call);
}

PlannedRender& Resources::plan_render(ExprId call) {
    const Arguments& args = script_.checked.at(call).args;
    std::string path = resolve(text(args.path));
    ReadReport rendered;
    rendered.data_type = "float";
    rendered.had_alpha = true;
    rendered.dither = raster::scene_dithers(scene(path));  // GL_DITHER reaches the 8-bit encoder
    reports_.push_back(rendered);
    raster::RenderRequest request;
    if (args.pass >= 0) request.pass = *raster::find_pass(text(args.pass));
    request.objects = strings(args.objects);
    request.lights = strings(args.lights);
    if (args.samples >= 0) request.samples = int(script_.checked.at(args.samples).value);  // a constant
    request.threads = options_.render_threads;
    RenderKey key{path, int(request.pass), request.objects, request.lights, request.samples};
    if (auto it = renders_.find(key); it != renders_.end()) return it->second;
    check_names(call);
    raster::RenderPlan plan = raster::plan(scene(path), request);
    Image pending(plan.display(), Box{});
    return renders_.emplace(key, PlannedRender{std::move(plan), std::move(pending), false, {}, false}).first->second;
}

void Resources::draw_needed(const Graph& graph, const std::vector<NodeId>& roots) {
    const std::vector<const Image*> read = graph.inputs_read(roots);
    for (auto& [key, r] : renders_) {
        if (r.drawn || std::find(read.begin(), read.end(), &r.image) == read.end()) continue;
        r.image = r.plan.draw();  // the Graph keeps pointing at r.image
        r.drawn = true;
        ++stats_.renders;
    }
}

std::vector<std::string> Resources::files(int frame) const {
    std::vector<std::string> out;
    std::set<std::string> seen;
    for (ExprId call : script_.checked.live_calls) {
        const CheckedExpr& c = script_.checked.at(call);
        if (c.function->kind != FunctionKind::Load && c.function->kind != FunctionKind::Render) continue;
        std::string path = text(c.args.path);
        if (c.function->kind == FunctionKind::Load) path = expand_frame(path, frame);
        path = resolve(path);
        if (seen.insert(path).second) out.push_back(path);
    }
    return out;
}

}  // namespace detail

}  // namespace comp::expr

// comp::expr — evaluation: fold numbers per frame, lower the live statements into one
// comp::Graph, read and render only what the result needs, run the fused evaluation.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "comp/expr/script.h"
#include "comp/io.h"
#include "comp/raster/render.h"
#include "functions.h"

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

namespace {

using detail::FunctionKind;

std::string quoted_location(const Script& s, SourceRange r) {
    auto [line, col] = s.source.line_column(r.begin);
    return s.source.name() + ": line " + std::to_string(line) + ", col " + std::to_string(col);
}

// Which expressions each statement's evaluation reaches, without recursion through names.
void collect_calls(const Ast& ast, ExprId id, std::vector<ExprId>& calls) {
    if (id < 0) return;
    const Expr& e = ast.at(id);
    if (e.kind == ExprKind::Call) calls.push_back(id);
    for (ExprId c : e.children) collect_calls(ast, c, calls);
}

}  // namespace

struct Evaluator::Impl {
    const Script& script;
    EvaluateOptions options;
    // Kept across frames: what does not depend on the frame number.
    std::map<std::string, std::shared_ptr<const raster::Scene>> scenes;
    using RenderKey = std::tuple<std::string, int, std::vector<std::string>, std::vector<std::string>, int>;
    // A render is planned while lowering (its data window comes from the rasterizer's vertex
    // stage alone) and drawn only once the Graph is built and still needs it: a render that
    // simplification removes (clear(X, Y), dissolve(X, 0), X in <disjoint>) is never shaded.
    struct Render {
        std::string path;
        raster::RenderRequest request;
        Box extent;      // what render() will cover
        Image image;     // the Graph's input: empty until drawn (same object afterwards)
        bool drawn = false;
    };
    std::map<RenderKey, Render> renders;
    struct Loaded {
        Image image;
        bool per_frame;
    };
    std::map<std::pair<std::string, std::string>, Loaded> loads;  // (path, colour space)
    Evaluator::Stats stats;

    Impl(const Script& s, EvaluateOptions o) : script(s), options(std::move(o)) {}

    const Ast& ast() const { return script.ast; }

    std::string resolve(const std::string& path) const {
        if (script.base_dir.empty() || std::filesystem::path(path).is_absolute()) return path;
        return (std::filesystem::path(script.base_dir) / path).string();
    }

    // ---- numbers ----
    double fold(ExprId id, int frame, const std::vector<double>& values) const {
        const Expr& e = ast().at(id);
        switch (e.kind) {
            case ExprKind::Number: return e.number;
            case ExprKind::Name: {
                if (e.text == "frame") return frame;
                return values.at(std::size_t(script.find(e.text)));
            }
            case ExprKind::Negate: return -fold(e.children[0], frame, values);
            case ExprKind::Arith: {
                double a = fold(e.children[0], frame, values), b = fold(e.children[1], frame, values);
                switch (e.arith) {
                    case '+': return a + b;
                    case '-': return a - b;
                    case '*': return a * b;
                    default: return a / b;  // a per-frame zero gives inf or nan: caught as out of range
                }
            }
            default: return 0;
        }
    }

    // The value of every live number statement at `frame`, in statement order.
    std::vector<double> numbers(int frame) const {
        std::vector<double> values(script.statements.size(), 0.0);
        for (std::size_t i = 0; i < script.statements.size(); ++i) {
            const StatementInfo& si = script.statements[i];
            if (si.type != Type::Number) continue;
            values[i] = si.per_frame ? fold(ast().statements[i].expr, frame, values) : si.value;
        }
        return values;
    }

    // Parameter ranges at `frame`, for the live statements.
    void check(int frame, const std::vector<double>& values) const {
        std::vector<Diagnostic> problems;
        for (ExprId c : live_calls({FunctionKind::Unary})) {
            const Expr& e = ast().at(c);
            ExprId p = detail::arguments(ast(), e).positional.at(1);
            std::string problem = detail::range_problem(detail::find_function(e.text)->unary, fold(p, frame, values));
            if (!problem.empty())
                problems.push_back(make_diagnostic(script.source, Code::OutOfRange, ast().at(p).range,
                                                   problem + " at frame " + std::to_string(frame)));
        }
        if (!problems.empty()) throw ScriptError(format(problems, script.source), problems);
    }

    std::vector<std::string> strings(ExprId list) const {
        std::vector<std::string> out;
        if (list < 0) return out;
        for (ExprId item : ast().at(list).children) out.push_back(ast().at(item).text);
        return out;
    }

    std::string load_colorspace(const detail::Arguments& args, const std::string& statement) const {
        if (auto it = options.colorspaces.find(statement); it != options.colorspaces.end()) return it->second;
        ExprId cs = args.find("colorspace");
        return cs >= 0 ? ast().at(cs).text : std::string();
    }

    const Image& load(const Expr& call, int frame, const std::string& statement) {
        detail::Arguments args = detail::arguments(ast(), call);
        const std::string& pattern = ast().at(args.positional.at(0)).text;
        std::string path = resolve(expand_frame(pattern, frame));
        std::string cs = load_colorspace(args, statement);
        auto key = std::make_pair(path, cs);
        auto it = loads.find(key);
        if (it == loads.end()) {
            ReadOptions ro;
            ro.colorspace = cs;
            it = loads.emplace(key, Loaded{read(path, ro), has_frame_pattern(pattern)}).first;
            ++stats.files_read;
        }
        return it->second.image;
    }

    const raster::Scene& scene(const std::string& path) {
        auto& scene = scenes[path];
        if (!scene) {
            scene = raster::load_scene(path);
            ++stats.scenes_loaded;
        }
        return *scene;
    }

    // objects= and lights= name things in the scene: an unknown one is a script error,
    // pointed at in the script, with the closest name the scene has.
    void check_names(const Expr& call) {
        detail::Arguments args = detail::arguments(ast(), call);
        const raster::Scene& sc = scene(resolve(ast().at(args.positional.at(0)).text));
        std::vector<Diagnostic> problems;
        for (const char* key : {"objects", "lights"}) {
            ExprId list = args.find(key);
            if (list < 0) continue;
            std::vector<std::string> names = std::string(key) == "objects" ? raster::object_names(sc) : raster::light_names(sc);
            for (ExprId item : ast().at(list).children) {
                const std::string& n = ast().at(item).text;
                if (std::find(names.begin(), names.end(), n) != names.end()) continue;
                std::string guess = closest(n, names), note;
                if (!guess.empty()) {
                    note = "did you mean '" + guess + "'?";
                } else {
                    note = std::string("the scene's ") + key + ":";
                    for (const auto& m : names) note += " " + m;
                }
                problems.push_back(make_diagnostic(script.source, Code::BadArgumentValue, ast().at(item).range,
                                                   std::string("the scene has no ") + (key[0] == 'o' ? "object" : "light") +
                                                       " named \"" + n + "\"",
                                                   note));
            }
        }
        if (!problems.empty()) throw ScriptError(format(problems, script.source), problems);
    }

    void check_scenes() {
        for (ExprId c : live_calls({FunctionKind::Render})) check_names(ast().at(c));
    }

    // The calls of the given kinds in the statements the result depends on, in source order.
    std::vector<ExprId> live_calls(std::initializer_list<FunctionKind> kinds) const {
        std::vector<ExprId> out;
        for (std::size_t i = 0; i < script.statements.size(); ++i) {
            if (!script.statements[i].live || script.statements[i].type != Type::Image) continue;
            std::vector<ExprId> calls;
            collect_calls(ast(), ast().statements[i].expr, calls);
            for (ExprId c : calls) {
                auto fn = detail::find_function(ast().at(c).text);
                if (fn && std::find(kinds.begin(), kinds.end(), fn->kind) != kinds.end()) out.push_back(c);
            }
        }
        return out;
    }

    Render& plan_render(const Expr& call) {
        detail::Arguments args = detail::arguments(ast(), call);
        std::string path = resolve(ast().at(args.positional.at(0)).text);
        raster::RenderRequest request;
        if (ExprId p = args.find("pass"); p >= 0) request.pass = *raster::find_pass(ast().at(p).text);
        request.objects = strings(args.find("objects"));
        request.lights = strings(args.find("lights"));
        if (ExprId n = args.find("samples"); n >= 0) request.samples = int(fold(n, 0, numbers(0)));
        request.threads = options.render_threads;
        // One render per distinct request, across statements and frames.
        RenderKey key{path, int(request.pass), request.objects, request.lights, request.samples};
        if (auto it = renders.find(key); it != renders.end()) return it->second;
        check_names(call);
        const raster::Scene& sc = scene(path);
        Render r{path, request, raster::render_extent(sc, request), Image(raster::scene_display(sc), Box{}), false};
        return renders.emplace(key, std::move(r)).first->second;
    }

    // Draws the planned renders that the values at `roots` still read.
    void draw_needed_renders(const Graph& g, const std::vector<NodeId>& roots) {
        const std::vector<const Image*> read = g.inputs_read(roots);
        std::set<const Image*> needed(read.begin(), read.end());
        for (auto& [key, r] : renders) {
            if (r.drawn || !needed.count(&r.image)) continue;
            Image image = raster::render(scene(r.path), r.request);
            if (!(image.data() == r.extent))
                throw Error(r.path + ": render covered " + to_string(image.data()) + ", planned " + to_string(r.extent));
            r.image = std::move(image);  // the Graph keeps pointing at r.image
            r.drawn = true;
            ++stats.renders;
        }
    }

    // ---- lowering ----
    struct Lowering {
        Graph graph;
        std::vector<NodeId> statement_nodes;
        std::map<std::string, NodeId, std::less<>> input_nodes;
    };

    NodeId lower(Lowering& l, ExprId id, int frame, const std::vector<double>& values, const Inputs& inputs,
                 const std::string& label) {
        const Expr& e = ast().at(id);
        switch (e.kind) {
            case ExprKind::Name: {
                int s = script.find(e.text);
                // Statements shadow nothing (redefinition is an error), so a name is either.
                if (s >= 0) return l.statement_nodes.at(std::size_t(s));
                if (auto it = l.input_nodes.find(e.text); it != l.input_nodes.end()) return it->second;
                auto in = inputs.find(e.text);
                if (in == inputs.end() || !in->second)
                    throw Error("input '" + e.text + "' has no image (bind it: " + e.text + "=FILE)");
                NodeId n = bound_input(l, *in->second, e.text);
                l.input_nodes.emplace(e.text, n);
                return n;
            }
            case ExprKind::Binary:
                return l.graph.binary(e.op, lower(l, e.children[0], frame, values, inputs, {}),
                                      lower(l, e.children[1], frame, values, inputs, {}));
            case ExprKind::Call: {
                auto fn = detail::find_function(e.text);
                detail::Arguments args = detail::arguments(ast(), e);
                switch (fn->kind) {
                    case FunctionKind::Binary:
                        return l.graph.binary(fn->binary, lower(l, args.positional[0], frame, values, inputs, {}),
                                              lower(l, args.positional[1], frame, values, inputs, {}));
                    case FunctionKind::Unary: {
                        // Numbers are folded in double and rounded to float once, here.
                        float p = float(fold(args.positional[1], frame, values));
                        return l.graph.unary(fn->unary, lower(l, args.positional[0], frame, values, inputs, {}), p);
                    }
                    case FunctionKind::Load: {
                        const Image& img = load(e, frame, label);
                        return l.graph.input(img, label.empty() ? "load(\"" + ast().at(args.positional[0]).text + "\")" : label);
                    }
                    case FunctionKind::Render: {
                        Render& r = plan_render(e);
                        return l.graph.input_pending(r.image, r.extent,
                                                  label.empty() ? std::string(script.source.slice(e.range)) : label);
                    }
                }
                break;
            }
            default: break;
        }
        throw Error("comp::expr: cannot lower " + to_string(ast(), id));  // the checker rules this out
    }

    // Streaming: bound inputs whose images are band buffers, with their whole data windows.
    const BandExtents* bands = nullptr;

    NodeId bound_input(Lowering& l, const Image& image, const std::string& name) {
        if (bands)
            if (auto b = bands->find(name); b != bands->end()) return l.graph.input_band(image, b->second, name);
        return l.graph.input(image, name);
    }

    Lowered lower_only(const Inputs& inputs, int frame, const BandExtents& band_extents) {
        std::vector<double> values = numbers(frame);
        check(frame, values);
        bands = &band_extents;
        struct Reset {
            const BandExtents*& b;
            ~Reset() { b = nullptr; }
        } reset{bands};
        Lowering l = lower_statements(inputs, frame, values);
        Lowered out{std::move(l.graph), l.statement_nodes.at(std::size_t(script.result)), {}};
        draw_needed_renders(out.graph, {out.result});
        out.description = number_lines(values) + "# result\n" + out.graph.describe(out.result);
        return out;
    }

    // "# NAME = value" for each live named number, as folded for this frame (for -v).
    std::string number_lines(const std::vector<double>& values) const {
        std::string lines;
        for (std::size_t i = 0; i < script.statements.size(); ++i) {
            const StatementInfo& si = script.statements[i];
            if (si.live && si.type == Type::Number && !ast().statements[i].name.empty())
                lines += "# " + ast().statements[i].name + " = " + std::to_string(values[i]) + "\n";
        }
        return lines;
    }

    Evaluation run(const Inputs& inputs, int frame) {
        std::vector<double> values = numbers(frame);
        check(frame, values);
        auto start = std::chrono::steady_clock::now();
        Lowering l = lower_statements(inputs, frame, values);
        return finish(l, inputs, values, start);
    }

    Lowering lower_statements(const Inputs& inputs, int frame, const std::vector<double>& values) {
        // load() files named by a frame pattern are re-read every frame; the rest stay.
        for (auto it = loads.begin(); it != loads.end();)
            it = it->second.per_frame ? loads.erase(it) : std::next(it);

        Lowering l{Graph(options.graph), std::vector<NodeId>(script.statements.size(), -1), {}};
        for (std::size_t i = 0; i < script.statements.size(); ++i) {
            const StatementInfo& si = script.statements[i];
            if (!si.live || si.type != Type::Image) continue;
            const Statement& st = ast().statements[i];
            try {
                l.statement_nodes[i] = lower(l, st.expr, frame, values, inputs, st.name);
            } catch (const ScriptError&) {
                throw;
            } catch (const IoError& e) {
                // Say which statement it was: "shot.comp: line 3, col 5: plate.exr: no such file"
                throw IoError(e.path(), std::string(e.what()).substr(e.path().size() + 2) + " (" +
                                            quoted_location(script, st.range) + ")");
            } catch (const Error& e) {
                throw Error(quoted_location(script, st.range) + ": " + e.what());
            }
        }
        return l;
    }

    Evaluation finish(Lowering& l, const Inputs& inputs, const std::vector<double>& values,
                      std::chrono::steady_clock::time_point start) {
        auto node_of = [&](const std::string& name) {
            int s = script.find(name);
            if (s >= 0) return l.statement_nodes.at(std::size_t(s));
            auto it = l.input_nodes.find(name);
            if (it != l.input_nodes.end()) return it->second;
            auto in = inputs.find(name);
            if (in == inputs.end() || !in->second) throw Error("input '" + name + "' has no image");
            NodeId n = bound_input(l, *in->second, name);
            l.input_nodes.emplace(name, n);
            return n;
        };

        Evaluation out;
        // The numbers as folded for this frame, then the DAG of each value evaluated.
        out.description = number_lines(values);
        NodeId root = l.statement_nodes.at(std::size_t(script.result));
        std::vector<NodeId> wanted{root};
        for (const auto& name : script.options.saves) wanted.push_back(node_of(name));
        draw_needed_renders(l.graph, wanted);
        auto lowered = std::chrono::steady_clock::now();
        // Saved values first. Where the result depends on one, it reads the saved image instead
        // of computing it again: exact in float32, where an intermediate is rounded to float
        // either way; in float64 mode the result is computed whole, so it rounds once.
        std::map<NodeId, const Image*> done;
        for (const auto& name : script.options.saves) {
            NodeId n = node_of(name);
            auto [it, fresh] = out.saved.emplace(name, Image());
            if (auto d = done.find(n); d != done.end()) {
                it->second = *d->second;
            } else {
                it->second = l.graph.evaluate(n, options.eval);
                done.emplace(n, &it->second);
            }
            out.description += "# " + name + "\n" + l.graph.describe(n);
        }
        out.description += "# result\n" + l.graph.describe(root);
        bool reuse = options.eval.precision == Precision::Float32 && !done.empty();
        if (auto d = done.find(root); d != done.end()) {
            out.result = *d->second;
        } else if (reuse && reuses(l.graph, root, done)) {
            Graph g(options.graph);
            NodeId r = substitute(l.graph, root, done, g);
            out.result = g.evaluate(r, options.eval);
        } else {
            out.result = l.graph.evaluate(root, options.eval);
        }
        auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
        out.prepare_ms = ms(start, lowered);
        out.composite_ms = ms(lowered, std::chrono::steady_clock::now());
        return out;
    }

    static bool reuses(const Graph& g, NodeId root, const std::map<NodeId, const Image*>& done) {
        for (NodeId n : g.schedule(root))
            if (done.count(n) && !g.is_input(n)) return true;
        return false;
    }

    // A copy of the DAG under root into `to`, with the nodes in `done` replaced by their images.
    static NodeId substitute(const Graph& from, NodeId root, const std::map<NodeId, const Image*>& done, Graph& to) {
        return from.substitute(root, done, to);
    }

    std::vector<std::string> files(int frame) const {
        std::vector<std::string> out;
        std::set<std::string> seen;
        for (ExprId c : live_calls({FunctionKind::Load, FunctionKind::Render})) {
            const Expr& e = ast().at(c);
            std::string path = ast().at(detail::arguments(ast(), e).positional.at(0)).text;
            if (detail::find_function(e.text)->kind == FunctionKind::Load) path = expand_frame(path, frame);
            path = resolve(path);
            if (seen.insert(path).second) out.push_back(path);
        }
        return out;
    }
};

Evaluator::Evaluator(const Script& script, EvaluateOptions options) {
    if (!script.ok()) throw ScriptError(script.format_diagnostics(), script.diagnostics);
    impl_ = std::make_unique<Impl>(script, std::move(options));
}

Evaluator::~Evaluator() = default;

void Evaluator::check_frame(int frame) const { impl_->check(frame, impl_->numbers(frame)); }

double Evaluator::number(int index, int frame) const { return impl_->numbers(frame).at(std::size_t(index)); }

std::vector<std::string> Evaluator::files(int frame) const { return impl_->files(frame); }

Evaluation Evaluator::run(const Inputs& inputs, int frame) { return impl_->run(inputs, frame); }

Lowered Evaluator::lower(const Inputs& inputs, int frame, const BandExtents& bands) {
    return impl_->lower_only(inputs, frame, bands);
}

void Evaluator::check_scenes() { impl_->check_scenes(); }

const Evaluator::Stats& Evaluator::stats() const { return impl_->stats; }

Image evaluate(const Script& script, const Inputs& inputs, int frame, const EvaluateOptions& options) {
    Evaluator e(script, options);
    return std::move(e.run(inputs, frame).result);
}

}  // namespace comp::expr

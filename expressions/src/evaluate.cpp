// comp::expr — evaluation, orchestrated: fold the numbers for a frame and check their
// ranges (numbers.h), lower the live statements into one comp::Graph (lower.h) with the
// images the Resources read and plan (resources.h), draw the renders it still needs, then
// run the fused evaluation of the saved values and the result.
#include <algorithm>
#include <chrono>
#include <map>

#include "comp/expr/script.h"
#include "comp/pass_through.h"
#include "lower.h"
#include "numbers.h"
#include "resources.h"

namespace comp::expr {

namespace {

// "# NAME = value" for each live named number, as folded for this frame (for -v).
std::string number_lines(const Script& script, const std::vector<double>& values) {
    std::string lines;
    for (std::size_t i = 0; i < script.statements.size(); ++i) {
        const StatementInfo& si = script.statements[i];
        if (si.live && si.type == Type::Number && !script.ast.statements[i].name.empty())
            lines += "# " + script.ast.statements[i].name + " = " + std::to_string(values[i]) + "\n";
    }
    return lines;
}

// Whether the value at `root` reads a saved value that is not an input itself.
bool reuses(const Graph& g, NodeId root, const std::map<NodeId, const Image*>& done) {
    for (NodeId n : g.schedule(root))
        if (done.count(n) && !g.is_input(n)) return true;
    return false;
}

}  // namespace

struct Evaluator::Impl {
    const Script& script;
    EvaluateOptions options;
    detail::Resources resources{script, options};  // kept across frames

    Impl(const Script& s, EvaluateOptions o) : script(s), options(std::move(o)) {}

    // The numbers of `frame`, range-checked.
    detail::FrameNumbers numbers(int frame) const {
        detail::FrameNumbers n{frame, detail::fold_statements(script, frame)};
        detail::check_ranges(script, frame, n.values);
        return n;
    }

    Lowered lower(const Inputs& inputs, int frame, const BandExtents& bands, const DeepFiles& deep_files) {
        if (script.deep_result())
            throw Error("the script's result is a deep image: it is evaluated whole (Evaluator::run), not as a Graph");
        detail::FrameNumbers n = numbers(frame);
        const DeepInputs no_deep;
        detail::Bindings bindings{inputs, bands, resources, no_deep, deep_files, options.stream_renders};
        detail::Lowering l(script, bindings, n, options.graph);
        resources.start_frame();
        l.lower_statements();
        Lowered out{l.release_graph(), l.result(), {}, {}, l.release_streamed()};
        resources.draw_needed(out.graph, {out.result});
        // A streamed render the simplified Graph no longer reads is dropped, never drawn.
        const std::vector<const Image*> read = out.graph.inputs_read({out.result});
        std::erase_if(out.streamed, [&](const StreamedValue& v) {
            return !v.deep && std::find(read.begin(), read.end(), v.band.get()) == read.end();
        });
        resources.count_streamed_renders(int(std::count_if(out.streamed.begin(), out.streamed.end(),
                                                           [](const StreamedValue& v) { return !v.deep; })));
        out.reads = resources.frame_reads();
        out.description = number_lines(script, n.values) + "# result\n" + out.graph.describe(out.result);
        return out;
    }

    Evaluation run(const Inputs& inputs, int frame, const DeepInputs& deep) {
        detail::FrameNumbers n = numbers(frame);
        auto start = std::chrono::steady_clock::now();
        const BandExtents whole;  // every input is a whole image
        const DeepFiles no_files;  // and every deep one
        detail::Bindings bindings{inputs, whole, resources, deep, no_files};
        detail::Lowering l(script, bindings, n, options.graph);
        resources.start_frame();
        l.lower_statements();
        Evaluation out;
        // The numbers as folded for this frame, then the DAG of each value evaluated.
        out.description = number_lines(script, n.values);
        NodeId root = l.result();  // -1 for a deep result
        std::vector<NodeId> wanted;
        if (root >= 0) wanted.push_back(root);
        for (std::size_t k = 0; k < script.options.saves.size(); ++k)
            if (!script.save_is_deep(k)) wanted.push_back(l.saved(k));
        resources.draw_needed(l.graph(), wanted);
        out.kept_from[""] = root >= 0 ? pass_through(l.graph(), root) : PassThrough{};  // a deep result keeps none
        for (std::size_t k = 0; k < script.options.saves.size(); ++k)
            if (!script.save_is_deep(k)) out.kept_from[script.options.saves[k]] = pass_through(l.graph(), l.saved(k));
        auto lowered = std::chrono::steady_clock::now();
        evaluate_saved_and_result(l, out);
        out.reads = resources.frame_reads();  // after the deep saves, whose load()s count too
        auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
        out.prepare_ms = ms(start, lowered);
        out.composite_ms = ms(lowered, std::chrono::steady_clock::now());
        return out;
    }

    // Saved values first. Where the result depends on one, it reads the saved image instead
    // of computing it again: exact in float32, where an intermediate is rounded to float
    // either way; in float64 mode the result is computed whole, so it rounds once.
    void evaluate_saved_and_result(detail::Lowering& l, Evaluation& out) const {
        const Graph& g = l.graph();
        std::map<NodeId, const Image*> done;
        for (std::size_t k = 0; k < script.options.saves.size(); ++k) {
            const std::string& name = script.options.saves[k];
            if (script.save_is_deep(k)) {
                const DeepImage& d = l.saved_deep(k);
                out.saved_deep.emplace(name, d);
                out.description += "# " + name + ": a deep image, " + std::to_string(d.sample_count()) + " samples\n";
                continue;
            }
            NodeId n = l.saved(k);
            auto [it, fresh] = out.saved.emplace(name, Image());
            if (auto d = done.find(n); d != done.end()) {
                it->second = *d->second;
            } else {
                it->second = g.evaluate(n, options.eval);
                done.emplace(n, &it->second);
                out.program += program("# " + name, g, n);
            }
            out.description += "# " + name + "\n" + g.describe(n);
        }
        NodeId root = l.result();
        if (script.deep_result()) {
            out.deep = l.take_deep_result();
            out.description += "# result: a deep image, " + std::to_string(out.deep->sample_count()) + " samples\n";
            return;
        }
        out.description += "# result\n" + g.describe(root);
        if (const Image* z = l.depth_result()) {  // computed already, with its Z
            out.result = *z;
            return;
        }
        bool reuse = options.eval.precision == Precision::Float32 && !done.empty();
        if (auto d = done.find(root); d != done.end()) {
            out.result = *d->second;
        } else if (reuse && reuses(g, root, done)) {
            Graph copy(options.graph);
            NodeId r = g.substitute(root, done, copy);
            out.result = copy.evaluate(r, options.eval);
            out.program += program("# result", copy, r);
        } else {
            out.result = g.evaluate(root, options.eval);
            out.program += program("# result", g, root);
        }
    }

    // What Graph::evaluate(root) ran, under `heading`: the program for root's whole extent
    // (nothing where that is empty: no program runs).
    std::string program(const std::string& heading, const Graph& g, NodeId root) const {
        if (g.extent(root).empty()) return {};
        return heading + "\n" + g.describe_program(root, g.extent(root), options.eval);
    }
};

Evaluator::Evaluator(const Script& script, EvaluateOptions options) {
    if (!script.ok()) throw ScriptError(script.format_diagnostics(), script.diagnostics);
    impl_ = std::make_unique<Impl>(script, std::move(options));
}

Evaluator::~Evaluator() = default;

void Evaluator::check_frame(int frame) const { impl_->numbers(frame); }

double Evaluator::number(int index, int frame) const {
    return detail::fold_statements(impl_->script, frame).at(std::size_t(index));
}

std::vector<std::string> Evaluator::files(int frame) const { return impl_->resources.files(frame); }

Evaluation Evaluator::run(const Inputs& inputs, int frame, const DeepInputs& deep) {
    return impl_->run(inputs, frame, deep);
}

DeepBands Evaluator::deep_result_bands(int frame, const DeepFiles& deep, std::vector<std::string>& inputs) {
    const Script& script = impl_->script;
    if (!script.deep_result() || !script.deep_streams())
        throw Error("the script's result is not deep inputs combined by over, out and tidy: evaluate it with run()");
    const detail::FrameNumbers n = impl_->numbers(frame);
    const Inputs none;
    const BandExtents no_bands;
    const DeepInputs no_deep;
    detail::Bindings bindings{none, no_bands, impl_->resources, no_deep, deep};
    detail::Lowering l(script, bindings, n, impl_->options.graph);
    return l.result_bands(inputs);
}

Lowered Evaluator::lower(const Inputs& inputs, int frame, const BandExtents& bands, const DeepFiles& deep) & {
    return impl_->lower(inputs, frame, bands, deep);
}

void Evaluator::check_scenes() { impl_->resources.check_scenes(); }

const Evaluator::Stats& Evaluator::stats() const { return impl_->resources.stats(); }

Image evaluate(const Script& script, const Inputs& inputs, int frame, const EvaluateOptions& options) {
    Evaluator e(script, options);
    if (script.deep_result())  // an Image cannot hold it, and nothing is dropped silently
        throw Error("the script's result is a deep image: evaluate it with Evaluator::run (Evaluation::deep)");
    return std::move(e.run(inputs, frame).result);
}

}  // namespace comp::expr

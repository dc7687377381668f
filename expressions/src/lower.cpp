// comp::expr — lowering the checked form into a Graph: operators become nodes, numbers are
// rounded to float once, names become the nodes of their statements or inputs, load() and
// render() calls the images the Resources read or plan.
#include "lower.h"

#include <algorithm>

#include "comp/deep.h"
#include "comp/depth.h"
#include "comp/io.h"
#include "numbers.h"

namespace comp::expr::detail {

namespace {

std::string quoted_location(const Script& s, SourceRange r) {
    auto [line, col] = s.source.line_column(r.begin);
    return s.source.name() + ": line " + std::to_string(line) + ", col " + std::to_string(col);
}

}  // namespace

Lowering::Lowering(const Script& script, const Bindings& bindings, const FrameNumbers& numbers,
                   const GraphOptions& options)
    : script_(script),
      bindings_(bindings),
      numbers_(numbers),
      graph_(options),
      statements_(script.statements.size(), -1),
      inputs_(script.options.inputs.size(), -1) {}

void Lowering::lower_statements() {
    for (std::size_t i = 0; i < script_.statements.size(); ++i) {
        const StatementInfo& si = script_.statements[i];
        if (!si.live || (si.type != Type::Image && si.type != Type::Deep)) continue;
        const Statement& st = script_.ast.statements[i];
        try {
            if (si.type == Type::Image)
                statements_[i] = lower(st.expr, st.name);
            else if (int(i) == script_.result)
                deep_result_ = deep(st.expr);  // other deep statements when something reads them
        } catch (const ScriptError&) {
            throw;
        } catch (const IoError& e) {
            // Say which statement it was: "shot.comp: line 3, col 5: plate.exr: no such file"
            throw IoError(e.path(), std::string(e.what()).substr(e.path().size() + 2) + " (" +
                                        quoted_location(script_, st.range) + ")");
        } catch (const Error& e) {
            throw Error(quoted_location(script_, st.range) + ": " + e.what());
        }
    }
}

NodeId Lowering::saved(std::size_t save) {
    const Reference& r = script_.checked.saves.at(save);
    if (r.kind == Reference::Kind::Input) return input(r.index, false);
    return statement(r.index);
}

const DeepImage& Lowering::saved_deep(std::size_t save) {
    const Reference& r = script_.checked.saves.at(save);
    if (r.kind == Reference::Kind::Input) return deep_input(r.index);
    return deep_statement(r.index);
}

const DeepImage& Lowering::deep_statement(int index) {
    auto it = deep_statements_.find(index);
    if (it == deep_statements_.end())
        it = deep_statements_.emplace(index, &deep(script_.ast.statements[std::size_t(index)].expr)).first;
    return *it->second;
}

const DeepImage& Lowering::deep_input(int index) const {
    const std::string& name = script_.options.inputs[std::size_t(index)];
    auto in = bindings_.deep.find(name);
    if (in == bindings_.deep.end() || !in->second)
        throw Error("input '" + name + "' has no deep image (bind it to a deep EXR: " + name + "=FILE.exr)");
    return *in->second;
}

const Image& Lowering::bound_image(int index, bool bind_hint) const {
    const std::string& name = script_.options.inputs[std::size_t(index)];
    auto in = bindings_.images.find(name);
    if (in == bindings_.images.end() || !in->second)
        throw Error("input '" + name + "' has no image" + (bind_hint ? " (bind it: " + name + "=FILE)" : ""));
    return *in->second;
}

NodeId Lowering::input(int index, bool bind_hint) {
    NodeId& node = inputs_.at(std::size_t(index));
    if (node >= 0) return node;
    const std::string& name = script_.options.inputs[std::size_t(index)];
    const Image& image = bound_image(index, bind_hint);
    if (auto b = bindings_.bands.find(name); b != bindings_.bands.end())
        node = graph_.input_band(image, b->second, name);
    else
        node = graph_.input(image, name);
    return node;
}

const DeepImage& Lowering::deep(ExprId id) {
    const CheckedExpr& c = script_.checked.at(id);
    if (c.refers.kind == Reference::Kind::Statement) return deep_statement(c.refers.index);
    if (c.refers.kind == Reference::Kind::Input) return deep_input(c.refers.index);
    return deep_call(id);
}

// The deep library's operations (comp/deep.h); each result is kept for the frame.
const DeepImage& Lowering::deep_call(ExprId id) {
    const CheckedExpr& c = script_.checked.at(id);
    const Arguments& args = c.args;
    Resources& r = bindings_.resources;
    switch (c.function->kind) {
        case FunctionKind::Binary: {
            const DeepImage& a = deep(args.a);
            const DeepImage& b = deep(args.b);  // the checker lets only over and out through
            return r.keep(c.function->binary == BinaryOp::Out ? deep_holdout(a, b) : deep_merge(a, b));
        }
        case FunctionKind::Load: return r.load_deep(id, numbers_.frame);
        case FunctionKind::Render: return r.render_deep(id);
        case FunctionKind::Tidy: return r.keep(tidy(deep(args.x)));
        case FunctionKind::Deepen: {
            if (args.parameter < 0) return r.keep(deepen(with_z(args.x, {})));
            // deepen(X, z): every sample at z, whatever depth X's evaluation keeps.
            const float z = float(fold(script_, args.parameter, numbers_.frame, numbers_.values));
            Image x = evaluated(args.x);
            if (x.has_depth())
                for (int y = x.data().y0; y < x.data().y1; ++y) std::fill_n(x.depth_row(y), x.data().width(), z);
            return r.keep(deepen(x, z));
        }
        default: break;
    }
    throw Error("comp::expr: cannot evaluate " + to_string(script_.ast, id) + " as a deep image");
}

// A flat value with its depth channel: what the checker marks has_z.
const Image& Lowering::with_z(ExprId id, const std::string& label) {
    const CheckedExpr& c = script_.checked.at(id);
    if (c.refers.kind == Reference::Kind::Statement) {
        const Statement& st = script_.ast.statements[std::size_t(c.refers.index)];
        return with_z(st.expr, st.name);
    }
    if (c.refers.kind == Reference::Kind::Input) return bound_image(c.refers.index, true);
    Resources& r = bindings_.resources;
    const Arguments& args = c.args;
    switch (c.function ? c.function->kind : FunctionKind::Binary) {
        case FunctionKind::Load: return r.load(id, numbers_.frame, label);
        case FunctionKind::Render: return r.render_now(id);
        case FunctionKind::Flatten:
        case FunctionKind::Zover: {
            auto it = with_z_.find(id);
            if (it != with_z_.end()) return *it->second;
            const Image& v = c.function->kind == FunctionKind::Flatten
                                 ? r.keep(flatten(deep(args.x)))
                                 : r.keep(zover(with_z(args.a, {}), with_z(args.b, {})));
            return *with_z_.emplace(id, &v).first->second;
        }
        default: break;
    }
    throw Error("comp::expr: " + to_string(script_.ast, id) + " has no depth channel");
}

const Image* Lowering::depth_result() {
    if (script_.result < 0) return nullptr;
    ExprId id = script_.ast.statements[std::size_t(script_.result)].expr;
    while (script_.checked.at(id).refers.kind == Reference::Kind::Statement)
        id = script_.ast.statements[std::size_t(script_.checked.at(id).refers.index)].expr;
    const auto& fn = script_.checked.at(id).function;
    if (!fn || (fn->kind != FunctionKind::Flatten && fn->kind != FunctionKind::Zover)) return nullptr;
    return &with_z(id, {});
}

// A flat value evaluated now through the Graph (its renders drawn first).
Image Lowering::evaluated(ExprId id) {
    const NodeId n = lower(id, {});
    bindings_.resources.draw_needed(graph_, {n});
    return graph_.evaluate(n, bindings_.resources.eval_options());
}

// `label` names the statement whose whole value `id` is (empty for a part of one): the
// Graph's input is called after it, and --colorspace applies to a load() by that name.
NodeId Lowering::lower(ExprId id, const std::string& label) {
    const CheckedExpr& c = script_.checked.at(id);
    // Statements shadow nothing (redefinition is an error), so a name is one or the other.
    if (c.refers.kind == Reference::Kind::Statement) return statement(c.refers.index);
    if (c.refers.kind == Reference::Kind::Input) return input(c.refers.index, true);
    if (c.function) return call(id, label);
    throw Error("comp::expr: cannot lower " + to_string(script_.ast, id));  // the checker rules this out
}

NodeId Lowering::call(ExprId id, const std::string& label) {
    const CheckedExpr& c = script_.checked.at(id);
    const Arguments& args = c.args;
    switch (c.function->kind) {
        case FunctionKind::Binary: return graph_.binary(c.function->binary, lower(args.a, {}), lower(args.b, {}));
        case FunctionKind::Unary: {
            // Numbers are folded in double and rounded to float once, here.
            float p = float(fold(script_, args.parameter, numbers_.frame, numbers_.values));
            return graph_.unary(c.function->unary, lower(args.x, {}), p);
        }
        case FunctionKind::Load: {
            const Image& img = bindings_.resources.load(id, numbers_.frame, label);
            return graph_.input(img, label.empty() ? "load(\"" + script_.ast.at(args.path).text + "\")" : label);
        }
        case FunctionKind::Render: {
            PlannedRender& r = bindings_.resources.plan_render(id);
            std::string name = label.empty() ? std::string(script_.source.slice(script_.ast.at(id).range)) : label;
            // Drawn already (for zover or deepen): the Graph reads that image.
            if (bindings_.stream_renders && !r.drawn) return streamed_render(r, std::move(name));
            return graph_.input_pending(r.image, r.plan.extent(), std::move(name));
        }
        case FunctionKind::Translate:
        case FunctionKind::Crop:
        case FunctionKind::Reformat: return place(c.function->kind, args);
        case FunctionKind::Flatten:
            if (!bindings_.deep_files.empty() && script_.deep_of_inputs(args.x)) return streamed_flatten(id, label);
            [[fallthrough]];
        case FunctionKind::Zover: {
            // Computed outside the Graph, whole; an input of the fused pass from here on.
            std::string name = label.empty() ? std::string(script_.source.slice(script_.ast.at(id).range)) : label;
            return graph_.input(with_z(id, label), std::move(name));
        }
        case FunctionKind::Deepen:
        case FunctionKind::Tidy: break;  // deep values: the checker keeps them out of the Graph
    }
    throw Error("comp::expr: cannot lower " + to_string(script_.ast, id));
}

NodeId Lowering::streamed_flatten(ExprId id, const std::string& label) {
    StreamedValue v;
    v.name = label.empty() ? std::string(script_.source.slice(script_.ast.at(id).range)) : label;
    auto source = std::make_unique<DeepFlattenSource>(deep_bands(script_.checked.at(id).args.x, v.inputs));
    v.deep = &source->bands();
    v.source = std::move(source);
    return add_streamed(std::move(v));
}

NodeId Lowering::streamed_render(PlannedRender& render, std::string name) {
    if (auto it = streamed_renders_.find(&render); it != streamed_renders_.end())
        return graph_.input_band(*it->second, render.plan.extent(), std::move(name));
    StreamedValue v;
    v.name = std::move(name);
    v.source = render.plan.bands();
    const NodeId node = add_streamed(std::move(v));
    streamed_renders_.emplace(&render, streamed_.back().band.get());
    return node;
}

// v's band buffer, and the band input of the Graph that reads it, over its source's data window.
NodeId Lowering::add_streamed(StreamedValue v) {
    v.band = std::make_unique<Image>(v.source->display(), Box{});
    const NodeId node = graph_.input_band(*v.band, v.source->data(), v.name);
    streamed_.push_back(std::move(v));
    return node;
}

// The deep value at `id` (Script::deep_of_inputs) as operations over its inputs' files.
DeepBands Lowering::deep_bands(ExprId id, std::vector<std::string>& inputs) const {
    const CheckedExpr& c = script_.checked.at(id);
    if (c.refers.kind == Reference::Kind::Statement)
        return deep_bands(script_.ast.statements[std::size_t(c.refers.index)].expr, inputs);
    if (c.refers.kind == Reference::Kind::Input) {
        const std::string& name = script_.options.inputs[std::size_t(c.refers.index)];
        auto file = bindings_.deep_files.find(name);
        if (file == bindings_.deep_files.end())
            throw Error("input '" + name + "' has no deep file (bind it to a deep EXR: " + name + "=FILE.exr)");
        inputs.push_back(name);
        return DeepBands::file(file->second);
    }
    if (c.function->kind == FunctionKind::Tidy) return DeepBands::tidy(deep_bands(c.args.x, inputs));
    DeepBands a = deep_bands(c.args.a, inputs);
    DeepBands b = deep_bands(c.args.b, inputs);  // the checker lets only over and out through
    return c.function->binary == BinaryOp::Out ? DeepBands::holdout(std::move(a), std::move(b))
                                               : DeepBands::merge(std::move(a), std::move(b));
}

// The whole numbers were range-checked (place_problem) for this frame before lowering.
NodeId Lowering::place(FunctionKind kind, const Arguments& args) {
    int n[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < args.numbers.size() && args.numbers[i] >= 0; ++i)
        n[i] = int(fold(script_, args.numbers[i], numbers_.frame, numbers_.values));
    const NodeId x = lower(args.x, {});
    if (kind == FunctionKind::Translate) return graph_.translate(x, n[0], n[1]);
    if (kind == FunctionKind::Crop) {
        if (n[2] < n[0] || n[3] < n[1])
            throw Error("crop's box [" + std::to_string(n[0]) + "," + std::to_string(n[2]) + ")x[" +
                        std::to_string(n[1]) + "," + std::to_string(n[3]) + ") is inverted at frame " +
                        std::to_string(numbers_.frame));
        return graph_.crop(x, Box{n[0], n[1], n[2], n[3]});
    }
    auto keyword = [&](ExprId id, const char* fallback) { return id >= 0 ? script_.ast.at(id).text : fallback; };
    if (keyword(args.resize, "scale") == "none") return graph_.reframe(x, Box{0, 0, n[0], n[1]});
    return graph_.resample(x, n[0], n[1], *find_resample_filter(keyword(args.filter, "lanczos3")));
}

}  // namespace comp::expr::detail

// comp::expr — lowering the checked form into a Graph: operators become nodes, numbers are
// rounded to float once, names become the nodes of their statements or inputs, load() and
// render() calls the images the Resources read or plan.
#include "lower.h"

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
        if (!si.live || si.type != Type::Image) continue;
        const Statement& st = script_.ast.statements[i];
        try {
            statements_[i] = lower(st.expr, st.name);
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

NodeId Lowering::input(int index, bool bind_hint) {
    NodeId& node = inputs_.at(std::size_t(index));
    if (node >= 0) return node;
    const std::string& name = script_.options.inputs[std::size_t(index)];
    auto in = bindings_.images.find(name);
    if (in == bindings_.images.end() || !in->second)
        throw Error("input '" + name + "' has no image" + (bind_hint ? " (bind it: " + name + "=FILE)" : ""));
    if (auto b = bindings_.bands.find(name); b != bindings_.bands.end())
        node = graph_.input_band(*in->second, b->second, name);
    else
        node = graph_.input(*in->second, name);
    return node;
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
            return graph_.input_pending(r.image, r.plan.extent(), std::move(name));
        }
        case FunctionKind::Translate:
        case FunctionKind::Crop:
        case FunctionKind::Reformat: return place(c.function->kind, args);
    }
    throw Error("comp::expr: cannot lower " + to_string(script_.ast, id));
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

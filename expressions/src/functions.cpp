// comp::expr (internal) — callable names, keyword arguments and the parameter range policy.
#include "functions.h"

#include <cmath>
#include <sstream>

namespace comp::expr::detail {

std::optional<Function> find_function(std::string_view name) {
    if (auto op = binary_function(name)) return Function{FunctionKind::Binary, *op};
    for (const auto& row : unary_ops())
        if (row.name == name) return Function{FunctionKind::Unary, BinaryOp::Over, row.op};
    if (name == "load") return Function{FunctionKind::Load};
    if (name == "render") return Function{FunctionKind::Render};
    return std::nullopt;
}

std::vector<std::string> function_names() {
    std::vector<std::string> out;
    for (const auto& row : binary_ops()) out.emplace_back(row.name);
    for (const auto& w : infix_keywords()) out.push_back(w);
    for (const auto& row : unary_ops()) out.emplace_back(row.name);
    out.emplace_back("load");
    out.emplace_back("render");
    return out;
}

const std::vector<KeywordSpec>& keywords(FunctionKind kind) {
    using K = KeywordSpec::Kind;
    static const std::vector<KeywordSpec> none;
    static const std::vector<KeywordSpec> load = {{"colorspace", K::String, &Arguments::colorspace},
                                                  {"layer", K::String, &Arguments::layer},
                                                  {"part", K::String, &Arguments::part}};
    static const std::vector<KeywordSpec> render = {{"pass", K::String, &Arguments::pass},
                                                    {"objects", K::StringList, &Arguments::objects},
                                                    {"lights", K::StringList, &Arguments::lights},
                                                    {"samples", K::Count, &Arguments::samples}};
    switch (kind) {
        case FunctionKind::Load: return load;
        case FunctionKind::Render: return render;
        default: return none;
    }
}

std::string range_problem(UnaryOp op, double value) {
    const UnaryOpInfo& row = info(op);
    auto shown = [](double v) {
        std::ostringstream s;
        s << v;
        return s.str();
    };
    std::string what = std::string(row.name) + "'s " + std::string(row.parameter);
    if (!std::isfinite(value)) return what + " must be a finite number, got " + shown(value);
    if (row.scales_alpha && (value < 0 || value > 1))
        return what + " must be in [0, 1], got " + shown(value);
    if (value < 0) return what + " must be >= 0 (above 1 it brightens), got " + shown(value);
    return {};
}

std::string range_text(UnaryOp op) {
    return info(op).scales_alpha ? "[0, 1]" : ">= 0 (above 1 brightens)";
}

WrittenArguments written_arguments(const Ast& ast, const Expr& call) {
    WrittenArguments a;
    for (ExprId c : call.children) {
        const Expr& e = ast.at(c);
        if (e.kind == ExprKind::Keyword)
            a.keyword.emplace_back(e.text, e.children.at(0));
        else
            a.positional.push_back(c);
    }
    return a;
}

}  // namespace comp::expr::detail

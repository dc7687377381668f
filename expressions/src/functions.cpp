// comp::expr (internal) — callable names, keyword arguments and the parameter range policy.
#include "functions.h"

#include <cmath>
#include <sstream>

#include "comp/graph.h"

namespace comp::expr::detail {

namespace {
// The functions that are not operators of the table, for suggestions.
constexpr const char* other_functions[] = {"load",   "render",  "translate", "crop", "reformat",
                                           "flatten", "deepen", "tidy",      "zover"};
}  // namespace

std::optional<Function> find_function(std::string_view name) {
    if (auto op = binary_function(name)) return Function{FunctionKind::Binary, *op};
    for (const auto& row : unary_ops())
        if (row.name == name) return Function{FunctionKind::Unary, BinaryOp::Over, row.op};
    if (name == "load") return Function{FunctionKind::Load};
    if (name == "render") return Function{FunctionKind::Render};
    if (name == "translate") return Function{FunctionKind::Translate};
    if (name == "crop") return Function{FunctionKind::Crop};
    if (name == "reformat") return Function{FunctionKind::Reformat};
    if (name == "flatten") return Function{FunctionKind::Flatten};
    if (name == "deepen") return Function{FunctionKind::Deepen};
    if (name == "tidy") return Function{FunctionKind::Tidy};
    if (name == "zover") return Function{FunctionKind::Zover};
    return std::nullopt;
}

std::vector<std::string> callable_names() {
    std::vector<std::string> out;
    for (const auto& row : binary_ops()) out.emplace_back(row.name);
    for (const auto& row : unary_ops()) out.emplace_back(row.name);
    for (const char* f : other_functions) out.emplace_back(f);
    return out;
}

const PlaceSpec& place_spec(FunctionKind kind) {
    static const PlaceSpec translate{"translate(X, dx, dy)", {"dx", "dy"}};
    static const PlaceSpec crop{"crop(X, x0, y0, x1, y1)", {"x0", "y0", "x1", "y1"}};
    static const PlaceSpec reformat{"reformat(X, width, height, filter=\"lanczos3\", resize=\"scale\")",
                                    {"width", "height"}};
    return kind == FunctionKind::Translate ? translate : kind == FunctionKind::Crop ? crop : reformat;
}

bool is_place(FunctionKind kind) {
    return kind == FunctionKind::Translate || kind == FunctionKind::Crop || kind == FunctionKind::Reformat;
}

std::string place_problem(FunctionKind kind, std::size_t index, double value) {
    const PlaceSpec& spec = place_spec(kind);
    const std::string fn(spec.signature.substr(0, spec.signature.find('(')));
    std::ostringstream s;
    s << fn << "'s " << spec.numbers.at(index) << " must be ";
    // A reformat's side is held to 65536, the side of the largest result (docs/limits.md).
    const double lo = kind == FunctionKind::Reformat ? 1 : -2147483648.0;
    const double hi = kind == FunctionKind::Reformat ? 65536 : 2147483647.0;
    if (std::isfinite(value) && value == std::floor(value) && value >= lo && value <= hi) return {};
    if (kind == FunctionKind::Reformat)
        s << "a whole number of pixels from 1 to 65536";
    else
        s << "a whole number of pixels (within 32 bits)";
    s << ", got " << value;
    return s.str();
}

std::vector<std::string> resize_names() { return {"scale", "none"}; }

std::vector<std::string> filter_names() {
    std::vector<std::string> out;
    for (ResampleFilter f : {ResampleFilter::Lanczos3, ResampleFilter::Mitchell})
        out.emplace_back(resample_filter_name(f));
    return out;
}

std::vector<std::string> function_names() {
    std::vector<std::string> out;
    for (const auto& row : binary_ops()) out.emplace_back(row.name);
    for (const auto& w : infix_keywords()) out.push_back(w);
    for (const auto& row : unary_ops()) out.emplace_back(row.name);
    for (const char* f : other_functions) out.emplace_back(f);
    return out;
}

const std::vector<KeywordSpec>& keywords(FunctionKind kind) {
    using K = KeywordSpec::Kind;
    static const std::vector<KeywordSpec> none;
    static const std::vector<KeywordSpec> load = {{"colorspace", K::String, &Arguments::colorspace},
                                                  {"layer", K::String, &Arguments::layer},
                                                  {"part", K::String, &Arguments::part}};
    static const std::vector<KeywordSpec> reformat = {{"filter", K::String, &Arguments::filter},
                                                      {"resize", K::String, &Arguments::resize}};
    static const std::vector<KeywordSpec> render = {{"pass", K::String, &Arguments::pass},
                                                    {"objects", K::StringList, &Arguments::objects},
                                                    {"lights", K::StringList, &Arguments::lights},
                                                    {"samples", K::Count, &Arguments::samples}};
    switch (kind) {
        case FunctionKind::Load: return load;
        case FunctionKind::Render: return render;
        case FunctionKind::Reformat: return reformat;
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

// comp::expr (internal) — what a call can name, its keyword arguments, and the parameter
// range policy. The check phase resolves calls with these and the evaluator applies the
// same range policy per frame, so each rule is written once.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comp/expr/ast.h"
#include "comp/expr/checked.h"
#include "comp/ops.h"

namespace comp::expr::detail {

// The function a call names, from the operator table plus load and render. Case-sensitive.
std::optional<Function> find_function(std::string_view name);
// Every callable name, for suggestions.
std::vector<std::string> function_names();
// The names a call can use (no infix-only spellings): a misspelt call is matched among these
// first, so crp(...) suggests crop, not an operator.
std::vector<std::string> callable_names();

// Placement and framing (translate, crop, reformat): their whole-number arguments, the range
// each must be in, and the values of reformat's filter= and resize=.
struct PlaceSpec {
    std::string_view signature;               // "translate(X, dx, dy)"
    std::vector<std::string_view> numbers;    // "dx", "dy"
};
const PlaceSpec& place_spec(FunctionKind kind);
bool is_place(FunctionKind kind);
// "" when `value` is acceptable as argument `index` of `kind` (a whole number of pixels within
// 32 bits; a reformat's sides 1 to 65536), else what is wrong.
std::string place_problem(FunctionKind kind, std::size_t index, double value);
// reformat's keywords: resize="scale" (the default: filtered to the new size) or "none" (the
// frame only); filter= one of resample_filter_name's.
std::vector<std::string> resize_names();
std::vector<std::string> filter_names();

// Keyword arguments of load() and render(), what each must be, and the argument slot of the
// checked form it fills.
struct KeywordSpec {
    std::string_view name;
    enum class Kind { String, StringList, Count } kind;
    ExprId Arguments::*slot;
};
const std::vector<KeywordSpec>& keywords(FunctionKind kind);

// The range policy for unary parameters, from the table: every parameter must be finite
// and >= 0; one that scales alpha (dissolve's sigma, opaque's omega) must be <= 1, since
// alpha above 1 has no meaning as coverage; darken's phi, which scales only colour, may
// exceed 1 (a brightening). Returns an empty string when `value` is acceptable.
std::string range_problem(UnaryOp op, double value);
// The same policy in words, for --help and the docs: "[0, 1]" or ">= 0 (above 1 brightens)".
std::string range_text(UnaryOp op);

// The call's arguments as written: positional ones in order, keyword ones with their names.
struct WrittenArguments {
    std::vector<ExprId> positional;
    std::vector<std::pair<std::string, ExprId>> keyword;  // (name, value expression)
};
WrittenArguments written_arguments(const Ast& ast, const Expr& call);

}  // namespace comp::expr::detail

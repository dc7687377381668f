// comp::expr (internal) — what a call can name, its keyword arguments, and the parameter
// range policy. The check phase resolves calls with these and the evaluator applies the
// same range policy per frame, so each rule is written once.
#pragma once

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

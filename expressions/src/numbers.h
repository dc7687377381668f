// comp::expr (internal) — the language's numbers: one evaluator serves the check phase's
// constant folding and the per-frame folding before each frame is lowered, so a number has
// one value whichever stage computes it.
#pragma once

#include <vector>

#include "comp/expr/script.h"

namespace comp::expr::detail {

// x + y, x - y, x * y, x / y in double, as IEEE 754 does them.
double arith(char op, double a, double b);

// The rule for division by zero, in one place. Dividing by a zero that is known at compile
// time (both operands constant) is a script error, E211, which the checker reports. A
// divisor that is zero only at some frame divides as IEEE 754 does: the inf or nan it gives
// is not a finite parameter, so the range checks report it at that frame (E209 "... at
// frame N"); a number that no parameter uses is never checked.
bool divides_by_zero(char op, double divisor);

// The value of number expression `id` at `frame`: constants as the checker folded them,
// `frame` itself, and names of number statements from `statement_values`.
double fold(const Script& script, ExprId id, int frame, const std::vector<double>& statement_values);
// Every number statement's value at `frame`, in statement order (0 for the others).
std::vector<double> fold_statements(const Script& script, int frame);

// The range policy (range_problem) applied to the parameter of every live unary call at
// `frame`; throws ScriptError listing each one out of range.
void check_ranges(const Script& script, int frame, const std::vector<double>& statement_values);

}  // namespace comp::expr::detail

// comp::expr (internal) — the language's numbers: arithmetic, folding per frame, ranges.
#include "numbers.h"

#include <cmath>

#include "functions.h"

namespace comp::expr::detail {

double arith(char op, double a, double b) {
    switch (op) {
        case '+': return a + b;
        case '-': return a - b;
        case '*': return a * b;
        default: return a / b;  // a zero divisor that is not constant gives inf or nan (see divides_by_zero)
    }
}

bool divides_by_zero(char op, double divisor) { return op == '/' && divisor == 0; }

double fold(const Script& script, ExprId id, int frame, const std::vector<double>& statement_values) {
    const CheckedExpr& c = script.checked.at(id);
    if (c.lifetime == Lifetime::Constant) return c.value;
    const Expr& e = script.ast.at(id);
    switch (e.kind) {
        case ExprKind::Name:
            if (c.refers.kind == Reference::Kind::Frame) return frame;
            return statement_values.at(std::size_t(c.refers.index));
        case ExprKind::Negate: return -fold(script, e.children[0], frame, statement_values);
        case ExprKind::Arith:
            return arith(e.arith, fold(script, e.children[0], frame, statement_values),
                         fold(script, e.children[1], frame, statement_values));
        default: return 0;
    }
}

std::vector<double> fold_statements(const Script& script, int frame) {
    std::vector<double> values(script.statements.size(), 0.0);
    for (std::size_t i = 0; i < script.statements.size(); ++i) {
        const StatementInfo& si = script.statements[i];
        if (si.type != Type::Number) continue;
        values[i] = si.per_frame ? fold(script, script.ast.statements[i].expr, frame, values) : si.value;
    }
    return values;
}

void check_ranges(const Script& script, int frame, const std::vector<double>& statement_values) {
    std::vector<Diagnostic> problems;
    for (ExprId call : script.checked.live_calls) {
        const CheckedExpr& c = script.checked.at(call);
        if (c.function && is_place(c.function->kind)) {
            for (std::size_t i = 0; i < c.args.numbers.size() && c.args.numbers[i] >= 0; ++i) {
                const ExprId n = c.args.numbers[i];
                std::string problem = place_problem(c.function->kind, i, fold(script, n, frame, statement_values));
                if (!problem.empty())
                    problems.push_back(make_diagnostic(script.source, Code::OutOfRange, script.ast.at(n).range,
                                                       problem + " at frame " + std::to_string(frame)));
            }
            continue;
        }
        if (c.function && c.function->kind == FunctionKind::Deepen && c.args.parameter >= 0) {
            const double z = fold(script, c.args.parameter, frame, statement_values);
            if (!(std::isfinite(z) && z >= 0))
                problems.push_back(make_diagnostic(script.source, Code::OutOfRange,
                                                   script.ast.at(c.args.parameter).range,
                                                   "deepen's z must be a finite depth >= 0, got " + std::to_string(z) +
                                                       " at frame " + std::to_string(frame)));
            continue;
        }
        if (!c.function || c.function->kind != FunctionKind::Unary) continue;
        ExprId p = c.args.parameter;
        std::string problem = range_problem(c.function->unary, fold(script, p, frame, statement_values));
        if (!problem.empty())
            problems.push_back(make_diagnostic(script.source, Code::OutOfRange, script.ast.at(p).range,
                                               problem + " at frame " + std::to_string(frame)));
    }
    if (!problems.empty()) throw ScriptError(format(problems, script.source), problems);
}

}  // namespace comp::expr::detail

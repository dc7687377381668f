// comp::expr — the syntax tree and the parser.
//
// The tree lives in one arena (Ast::nodes) and nodes refer to their children by index:
// no owning pointers, no recursive destruction, and a parse is a plain value. Every node
// keeps its source range for diagnostics. Names are resolved later (check phase), so the
// parser knows only the shapes: `over(A, B)` is a Call here and becomes the same operator
// as `A over B` when checked.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comp/expr/diagnostic.h"
#include "comp/ops.h"

namespace comp::expr {

using ExprId = int;

enum class ExprKind {
    Number,    // 0.8, 1e-3
    String,    // "plate.exr"
    Name,      // Planet, t, frame
    List,      // ["Planet", "Moon"]: children are the items
    Negate,    // -x: children[0]
    Arith,     // x + y, x - y, x * y, x / y: `arith` is the operator character
    Binary,    // A over B: `op`; children[0] = A, children[1] = B
    Call,      // f(x, key=y): `text` is f; children are the arguments (Keyword nodes for key=y)
    Keyword,   // key=y inside a call: `text` is key, children[0] = y
};

struct Expr {
    ExprKind kind = ExprKind::Number;
    SourceRange range;           // the whole expression
    SourceRange op_range;        // Binary/Arith/Negate: the operator; Call/Keyword: the name
    double number = 0;           // Number
    std::string text;            // String (unquoted), Name, Call name, Keyword name
    char arith = 0;              // Arith: '+', '-', '*', '/'
    BinaryOp op = BinaryOp::Over;// Binary
    std::vector<ExprId> children;
};

struct Statement {
    std::string name;            // empty for a bare expression
    SourceRange name_range;      // the name, when there is one
    SourceRange range;           // the whole statement
    ExprId expr = -1;            // -1 when the statement did not parse
};

struct Ast {
    std::vector<Expr> nodes;
    std::vector<Statement> statements;

    const Expr& at(ExprId id) const { return nodes.at(std::size_t(id)); }
};

// The parser's limits, which keep any input from exhausting the stack.
inline constexpr int max_expression_depth = 256;   // nesting of operands within one statement
inline constexpr int max_errors = 50;              // then the parser stops reporting

// Parses a whole script. Syntax errors are appended to `diagnostics`; the parser
// resynchronizes at the next statement and goes on, so one run reports several. A statement
// that did not parse is kept with expr = -1 (its name stays defined, to avoid a cascade of
// "undefined name" errors).
Ast parse(const Source& source, std::vector<Diagnostic>& diagnostics);

// A canonical, fully parenthesized rendering for tests and -v: `(over (in A C) B)`.
// Both `A over B` and `over(A, B)` print as `(over A B)`; other calls as `(darken X 0.8)`,
// keyword arguments as `pass="color"`.
std::string to_string(const Ast& ast, ExprId id);
std::string to_string(const Ast& ast, const Statement& s);  // "D = (over (in A C) B)"

// Whether the word is one of the language's infix compositing keywords ("over", "held-out-by"),
// and which operator it names. Derived from the operator table in ops.h.
std::optional<BinaryOp> infix_keyword(std::string_view word);
// Every spelling of an infix keyword, for --help and suggestions.
std::vector<std::string> infix_keywords();
// The operator a call names: a function name from the table (`dst_atop`) or an infix
// keyword (`under(A, B)` is dst_over). Case-sensitive.
std::optional<BinaryOp> binary_function(std::string_view name);

}  // namespace comp::expr

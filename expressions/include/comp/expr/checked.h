// comp::expr — the checked form of a script: what the check phase resolved about every
// expression, so that later stages walk it instead of resolving anything again.
//
// One CheckedExpr per syntax-tree node (parallel to Ast::nodes): its type and lifetime
// (constant number, per-frame number, image), its folded value when constant, the
// statement, input or `frame` a name refers to, and for an operation (an infix operator or
// a call) the function it resolves to with its arguments by role (the operands, the
// parameter, load()'s path and colorspace=, render()'s pass=, objects=, ...). It is complete
// only for a script that compiled without errors; evaluation requires that.
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "comp/expr/ast.h"
#include "comp/ops.h"

namespace comp::expr {

// Image is a flat image (lowered into the fused Graph); Deep a deep image (comp/deep.h:
// samples per pixel), evaluated by the deep library outside the Graph and reaching it only
// through flatten(). The checker keeps the two apart: mixing them is E206.
enum class Type { Error, Number, Image, String, List, Deep };
std::string_view type_name(Type t);  // "a number", "an image", "a deep image", ...

// When a value is known: which stage computes it.
enum class Lifetime {
    Constant,  // folded at compile time (numbers; strings and lists are literal)
    PerFrame,  // a number that depends on `frame`: folded once per frame
    Image,     // pixels (flat or deep): lowered into the Graph, or evaluated by the deep library
};

// What a call (or an infix operator) names.
// Translate, Crop, Reformat: placement and framing (translate(X, dx, dy), crop(X, x0, y0, x1,
// y1), reformat(X, width, height, filter=, resize=)), with their whole-number arguments.
// Flatten, Tidy: flatten(D), tidy(D) of a deep D (`x`). Deepen: deepen(X) or deepen(X, z) (`x`,
// `parameter`), a flat X to a deep image. Zover: zover(A, B) of flat images with Z (`a`, `b`).
// Binary with deep operands is the deep form of its operator: over is deep merge, out deep
// holdout (the only two the checker lets through).
enum class FunctionKind { Binary, Unary, Load, Render, Translate, Crop, Reformat, Flatten, Deepen, Tidy, Zover };
struct Function {
    FunctionKind kind;
    BinaryOp binary = BinaryOp::Over;  // kind == Binary
    UnaryOp unary = UnaryOp::Darken;   // kind == Unary
};

// An operation's arguments by role; -1 where not given. Each names an expression node.
struct Arguments {
    ExprId a = -1, b = -1;          // Binary: the operands
    ExprId x = -1, parameter = -1;  // Unary: the image and the number
    ExprId path = -1;               // Load, Render: the file name (a string)
    ExprId colorspace = -1;         // Load: colorspace= (a string)
    ExprId layer = -1;              // Load: layer= (a string: an EXR's AOV layer, ReadOptions::layer)
    ExprId part = -1;               // Load: part= (a string: a part's name or index, ReadOptions::part)
    ExprId pass = -1;               // Render: pass= (a string)
    ExprId objects = -1;            // Render: objects= (a list of strings)
    ExprId lights = -1;             // Render: lights= (a list of strings)
    ExprId samples = -1;            // Render: samples= (a constant number)
    // Translate, Crop, Reformat: the image is `x`; these are its whole-number arguments in order
    // (dx dy; x0 y0 x1 y1; width height), -1 past the last.
    std::array<ExprId, 4> numbers{-1, -1, -1, -1};
    ExprId filter = -1;             // Reformat: filter= (a string)
    ExprId resize = -1;             // Reformat: resize= (a string)
};

// What a name refers to.
struct Reference {
    enum class Kind { None, Statement, Input, Frame };
    Kind kind = Kind::None;
    int index = -1;  // Statement: into Ast::statements; Input: into CompileOptions::inputs
};

struct CheckedExpr {
    Type type = Type::Error;  // Error where the check failed (or did not get to it)
    Lifetime lifetime = Lifetime::Constant;
    double value = 0;                  // a Constant number, folded
    Reference refers;                  // a Name: what it names
    std::optional<Function> function;  // a Call or an infix operator: what it computes
    Arguments args;                    // with `function`: its arguments by role
};

struct CheckedScript {
    std::vector<CheckedExpr> exprs;  // parallel to Ast::nodes
    std::vector<Reference> saves;    // parallel to CompileOptions::saves
    // The calls in the statements the result or a saved value depends on, statement by
    // statement, each statement's in preorder (the order the source reads).
    std::vector<ExprId> live_calls;

    const CheckedExpr& at(ExprId id) const { return exprs.at(std::size_t(id)); }
};

}  // namespace comp::expr

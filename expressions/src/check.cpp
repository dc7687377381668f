// comp::expr — the check phase: names, types, arities, keyword arguments, constant ranges
// and liveness. Every value gets a type and a lifetime (constant number, per-frame number,
// image), so the evaluator knows what to fold once and what to fold per frame. What it
// resolves it keeps, per expression, in the checked form (Script::checked, checked.h).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "comp/deep.h"
#include "comp/expr/script.h"
#include "comp/files.h"
#include "comp/raster/render.h"
#include "comp/suggest.h"
#include "functions.h"
#include "numbers.h"

namespace comp::expr {

std::string_view type_name(Type t) {
    switch (t) {
        case Type::Error: return "an erroneous value";
        case Type::Number: return "a number";
        case Type::Image: return "an image";
        case Type::String: return "a string";
        case Type::List: return "a list";
        case Type::Deep: return "a deep image";
    }
    return "?";
}

bool is_valid_name(std::string_view name) {
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
    return std::all_of(name.begin(), name.end(),
                       [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

bool is_reserved(std::string_view name) {
    return name == "frame" || detail::find_function(name).has_value() || infix_keyword(name).has_value();
}

int Script::find(std::string_view name) const {
    auto it = names.find(name);
    return it == names.end() ? -1 : it->second;
}

bool Script::scales() const {
    for (ExprId call : checked.live_calls) {
        const CheckedExpr& c = checked.at(call);
        if (c.function && c.function->kind == FunctionKind::Reformat &&
            (c.args.resize < 0 || ast.at(c.args.resize).text != "none"))
            return true;
    }
    return false;
}

bool Script::is_load_statement(std::string_view name) const {
    int i = find(name);
    if (i < 0) return false;
    ExprId id = ast.statements[std::size_t(i)].expr;
    if (id < 0) return false;
    const auto& fn = checked.at(id).function;  // the checker resolves every call's function first
    return fn && fn->kind == FunctionKind::Load;
}

bool Script::deep_result() const {
    return result >= 0 && statements[std::size_t(result)].type == Type::Deep;
}

bool Script::save_is_deep(std::size_t k) const {
    const Reference& r = checked.saves.at(k);
    if (r.kind == Reference::Kind::Statement) return statements.at(std::size_t(r.index)).type == Type::Deep;
    if (r.kind != Reference::Kind::Input) return false;
    const std::string& name = options.inputs.at(std::size_t(r.index));
    return std::find(options.deep_inputs.begin(), options.deep_inputs.end(), name) != options.deep_inputs.end();
}

bool Script::uses_depth() const {
    for (const StatementInfo& si : statements)
        if (si.live && si.type == Type::Deep) return true;
    for (ExprId call : checked.live_calls) {
        const CheckedExpr& c = checked.at(call);
        if (c.function && (c.function->kind == FunctionKind::Flatten || c.function->kind == FunctionKind::Zover))
            return true;
    }
    return false;
}

bool Script::deep_of_inputs(ExprId id) const {
    const CheckedExpr& c = checked.at(id);
    if (c.refers.kind == Reference::Kind::Statement)
        return deep_of_inputs(ast.statements[std::size_t(c.refers.index)].expr);
    if (c.refers.kind == Reference::Kind::Input) return true;  // the checker typed it deep: a deep binding
    if (!c.function) return false;
    if (c.function->kind == FunctionKind::Tidy) return deep_of_inputs(c.args.x);
    return c.function->kind == FunctionKind::Binary && deep_of_inputs(c.args.a) && deep_of_inputs(c.args.b);
}

bool Script::deep_streams() const {
    if (deep_result() && !deep_of_inputs(ast.statements[std::size_t(result)].expr)) return false;
    for (ExprId call : checked.live_calls) {
        const CheckedExpr& c = checked.at(call);
        if (!c.function) continue;
        if (c.function->kind == FunctionKind::Zover || c.function->kind == FunctionKind::Deepen) return false;
        if (c.function->kind == FunctionKind::Flatten && !deep_of_inputs(c.args.x)) return false;
    }
    return true;
}

namespace {

struct Value {
    Type type = Type::Error;
    bool per_frame = false;
    double constant = 0;  // when type == Number && !per_frame
    bool z = false;       // a flat image that keeps its depth channel (StatementInfo::has_z)
};

bool is_image(Type t) { return t == Type::Image || t == Type::Deep; }

// What converts between the two kinds of image, for the notes of E206.
constexpr const char* convert_note =
    "convert one: flatten(D) makes a flat image of a deep one; deepen(X) a deep one of a flat image with Z "
    "(deepen(X, z) at depth z)";
constexpr const char* z_sources =
    "a load() of a file with Z, a bound input, render(pass=\"depth\"), flatten() or zover(); a composite carries "
    "colour and alpha only";

Lifetime lifetime(const Value& v) {
    if (is_image(v.type)) return Lifetime::Image;
    return v.per_frame ? Lifetime::PerFrame : Lifetime::Constant;
}

class Checker {
  public:
    explicit Checker(Script& s) : s_(s), refs_(s.ast.statements.size()), input_refs_(s.ast.statements.size()) {
        for (const auto& d : s.diagnostics)
            if (d.severity == Severity::Error) ++errors_;
        for (std::size_t i = 0; i < s.options.inputs.size(); ++i) inputs_.emplace(s.options.inputs[i], int(i));
        for (std::size_t i = 0; i < s.ast.statements.size(); ++i) {
            const std::string& n = s.ast.statements[i].name;
            if (!n.empty()) s.names.emplace(n, int(i));  // the first definition wins
        }
    }

    void run() {
        check_inputs();
        for (std::size_t i = 0; i < s_.ast.statements.size(); ++i) statement(int(i));
        if (!s_.ast.statements.empty()) s_.result = int(s_.ast.statements.size()) - 1;
        check_result_and_saves();
        liveness();
        collect_live_calls();
        if (!has_errors(s_.diagnostics)) warn_unused();
    }

  private:
    // Errors beyond the parser's bound are not reported (the script has failed anyway), and
    // their suggestions, the costly part, are not computed.
    bool capped() const { return errors_ >= max_errors; }

    void error(Code code, SourceRange range, std::string message, std::string note = {}) {
        if (info(code).severity == Severity::Error && errors_++ >= max_errors) return;
        s_.diagnostics.push_back(make_diagnostic(s_.source, code, range, std::move(message), std::move(note)));
    }
    void command_line(Code code, std::string message, std::string note = {}) {
        if (info(code).severity == Severity::Error && errors_++ >= max_errors) return;
        s_.diagnostics.push_back(make_command_line_diagnostic(code, std::move(message), std::move(note)));
    }

    void check_inputs() {
        for (const auto& name : s_.options.inputs) {
            if (!is_valid_name(name))
                command_line(Code::BadBindingName, "input name '" + name +
                                                       "' is not a name (letters, digits and '_', not starting "
                                                       "with a digit)");
            else if (is_reserved(name))
                command_line(Code::BadBindingName,
                             "input name '" + name + "' is reserved by the language (an operator or function)");
        }
    }

    // Names visible at statement `current`: the inputs and the statements before it.
    std::vector<std::string> visible(int current) const {
        std::vector<std::string> out(s_.options.inputs.begin(), s_.options.inputs.end());
        for (int i = 0; i < current; ++i)
            if (!s_.ast.statements[std::size_t(i)].name.empty()) out.push_back(s_.ast.statements[std::size_t(i)].name);
        if (s_.options.frames) out.emplace_back("frame");
        return out;
    }

    void statement(int index) {
        const Statement& st = s_.ast.statements[std::size_t(index)];
        StatementInfo& si = s_.statements[std::size_t(index)];
        current_ = index;
        if (st.expr >= 0) {
            Value v = expr(st.expr);
            si.type = v.type;
            si.per_frame = v.per_frame;
            si.value = v.constant;
            si.has_z = v.z;
            if (v.type == Type::String || v.type == Type::List) {
                error(Code::TypeMismatch, s_.ast.at(st.expr).range,
                      "a statement's value must be an image or a number, found " + std::string(type_name(v.type)),
                      "strings and lists are arguments of load() and render()");
                si.type = Type::Error;
            }
        }
        if (st.name.empty()) return;
        if (is_reserved(st.name)) {
            if (!infix_keyword(st.name))  // the parser has already reported operators
                error(Code::ReservedName, st.name_range,
                      "'" + st.name + "' is reserved by the language and cannot be used as a name");
        } else if (auto it = s_.names.find(st.name); it != s_.names.end() && it->second != index) {
            auto [line, col] = s_.source.line_column(s_.ast.statements[std::size_t(it->second)].name_range.begin);
            error(Code::Redefinition, st.name_range,
                  "'" + st.name + "' is already defined at line " + std::to_string(line),
                  "a name is defined once; give the new value its own name");
        } else if (inputs_.count(st.name)) {
            error(Code::Redefinition, st.name_range, "'" + st.name + "' is already bound on the command line",
                  "remove the binding " + st.name + "=FILE or rename the statement");
        }
        defined_.emplace(st.name, index);
    }

    CheckedExpr& checked(ExprId id) { return s_.checked.exprs[std::size_t(id)]; }

    // Checks expression `id` and records what it is in the checked form.
    Value expr(ExprId id) {
        Value v = visit(id);
        CheckedExpr& c = checked(id);
        c.type = v.type;
        c.lifetime = lifetime(v);
        c.value = v.constant;
        return v;
    }

    Value visit(ExprId id) {
        const Expr& e = s_.ast.at(id);
        switch (e.kind) {
            case ExprKind::Number: return {Type::Number, false, e.number};
            case ExprKind::String: return {Type::String};
            case ExprKind::List: {
                for (ExprId c : e.children) expr(c);
                return {Type::List};
            }
            case ExprKind::Keyword: return expr(e.children.at(0));  // reported by the call
            case ExprKind::Name: return name(id, e);
            case ExprKind::Negate: {
                Value v = number_operand(e.children[0], "'-'", "");
                if (v.type != Type::Number) return {};
                return {Type::Number, v.per_frame, -v.constant};
            }
            case ExprKind::Arith: return arith(e);
            case ExprKind::Binary: {
                checked(id).function = Function{FunctionKind::Binary, e.op};
                checked(id).args.a = e.children[0];
                checked(id).args.b = e.children[1];
                const std::string what = "'" + std::string(s_.source.slice(e.op_range)) + "'";
                Value a = any_image_operand(e.children[0], what, " on its left");
                Value b = any_image_operand(e.children[1], what, " on its right");
                return binary_value(e, e.op, what, a, b);
            }
            case ExprKind::Call: return call(id, e);
        }
        return {};
    }

    Value name(ExprId id, const Expr& e) {
        Reference& refers = checked(id).refers;
        if (e.text == "frame") {
            if (!s_.options.frames) {
                error(Code::FrameWithoutSequence, e.range, "'frame' is only defined when processing a sequence",
                      "give the frame range with --frames A-B");
                return {};
            }
            refers = {Reference::Kind::Frame, -1};
            return {Type::Number, true, 0};
        }
        if (auto it = defined_.find(e.text); it != defined_.end()) {
            refers = {Reference::Kind::Statement, it->second};
            refs_[std::size_t(current_)].push_back(it->second);
            const StatementInfo& si = s_.statements[std::size_t(it->second)];
            return {si.type, si.per_frame, si.value, si.has_z};
        }
        if (auto it = inputs_.find(e.text); it != inputs_.end()) {
            refers = {Reference::Kind::Input, it->second};
            input_refs_[std::size_t(current_)].push_back(it->second);
            const auto& deep = s_.options.deep_inputs;
            if (std::find(deep.begin(), deep.end(), e.text) != deep.end()) return {Type::Deep};
            return {Type::Image, false, 0, true};
        }
        if (auto it = s_.names.find(e.text); it != s_.names.end()) {
            auto [line, col] = s_.source.line_column(s_.ast.statements[std::size_t(it->second)].name_range.begin);
            error(Code::UndefinedName, e.range,
                  "'" + e.text + "' is used before it is defined (at line " + std::to_string(line) + ")",
                  "statements run in order: define a name before using it");
            return {};
        }
        if (detail::find_function(e.text) || infix_keyword(e.text)) {
            error(Code::UndefinedName, e.range, "'" + e.text + "' is a function, not a value",
                  "call it: " + e.text + "(...)");
            return {};
        }
        error(Code::UndefinedName, e.range, "undefined name '" + e.text + "'",
              capped() ? std::string() : did_you_mean(e.text, visible(current_)));
        return {};
    }

    Value number_operand(ExprId id, const std::string& what, const std::string& side) {
        Value v = expr(id);
        if (v.type == Type::Number || v.type == Type::Error) return v;
        error(Code::TypeMismatch, s_.ast.at(id).range,
              what + " needs a number" + side + ", found " + std::string(type_name(v.type)),
              v.type == Type::Image ? "images combine with the compositing operators (over, plus, ...), and are "
                                      "scaled by darken(), dissolve() and opaque()"
                                    : "");
        return {};
    }

    // A flat image (a deep one is E206, with how to flatten it).
    Value image_operand(ExprId id, const std::string& what, const std::string& side) {
        Value v = expr(id);
        if (v.type == Type::Image || v.type == Type::Error) return v;
        if (v.type == Type::Deep)
            error(Code::TypeMismatch, s_.ast.at(id).range, what + " needs a flat image" + side + ", found a deep image",
                  "flatten(...) makes a flat image of a deep one");
        else
            error(Code::TypeMismatch, s_.ast.at(id).range,
                  what + " needs an image" + side + ", found " + std::string(type_name(v.type)));
        return {};
    }

    Value deep_operand(ExprId id, const std::string& what, const std::string& side) {
        Value v = expr(id);
        if (v.type == Type::Deep || v.type == Type::Error) return v;
        error(Code::TypeMismatch, s_.ast.at(id).range,
              what + " needs a deep image" + side + ", found " + std::string(type_name(v.type)),
              v.type == Type::Image ? "deepen(X) makes a deep image of a flat one with Z (deepen(X, z) at depth z)" : "");
        return {};
    }

    // A flat or a deep image: a binary operator's operand, matched against the other by binary_value.
    Value any_image_operand(ExprId id, const std::string& what, const std::string& side) {
        Value v = expr(id);
        if (is_image(v.type) || v.type == Type::Error) return v;
        error(Code::TypeMismatch, s_.ast.at(id).range,
              what + " needs an image" + side + ", found " + std::string(type_name(v.type)));
        return {};
    }

    // A flat image that keeps its Z, for zover() and deepen(X).
    Value z_operand(ExprId id, const std::string& what, const std::string& side) {
        Value v = image_operand(id, what, side);
        if (v.type != Type::Image || v.z) return v;
        error(Code::TypeMismatch, s_.ast.at(id).range, what + " needs an image with Z" + side + ", found one without",
              std::string("images with Z: ") + z_sources);
        return {};
    }

    // Two image operands of `op`: both flat (a flat result), or both deep for over (deep
    // merge) and out (deep holdout); any other mix is E206 saying how to convert.
    Value binary_value(const Expr& e, BinaryOp op, const std::string& what, const Value& a, const Value& b) {
        if (!is_image(a.type) || !is_image(b.type)) return {};
        if (a.type == Type::Image && b.type == Type::Image) return {Type::Image};
        if (a.type != b.type) {
            error(Code::TypeMismatch, e.range,
                  what + " mixes a " + (a.type == Type::Deep ? "deep" : "flat") + " image on its left with a " +
                      (b.type == Type::Deep ? "deep" : "flat") + " one on its right",
                  convert_note);
            return {};
        }
        if (op == BinaryOp::Over || op == BinaryOp::Out) return {Type::Deep};
        error(Code::TypeMismatch, e.range,
              what + " has no deep form: deep images combine with over (deep merge) and out (deep holdout)",
              "flatten(...) both operands to composite them flat");
        return {};
    }

    Value arith(const Expr& e) {
        std::string what = std::string("'") + e.arith + "'";
        Value a = number_operand(e.children[0], what, " on its left");
        Value b = number_operand(e.children[1], what, " on its right");
        if (a.type != Type::Number || b.type != Type::Number) return {};
        Value v{Type::Number, a.per_frame || b.per_frame, 0};
        if (!v.per_frame) {
            if (detail::divides_by_zero(e.arith, b.constant)) {
                error(Code::DivisionByZero, s_.ast.at(e.children[1]).range, "division by zero");
                return {};
            }
            v.constant = detail::arith(e.arith, a.constant, b.constant);
        }
        return v;
    }

    Value call(ExprId id, const Expr& e) {
        auto fn = detail::find_function(e.text);
        checked(id).function = fn;
        if (!fn) {
            for (ExprId c : e.children) expr(c);
            // Call syntax: a function is meant first, an infix-only spelling only if none is close.
            std::string note = capped() ? std::string() : did_you_mean(e.text, detail::callable_names());
            if (note.empty() && !capped()) note = did_you_mean(e.text, detail::function_names());
            if (defined_.count(e.text) || inputs_.count(e.text))
                error(Code::UnknownFunction, e.op_range, "'" + e.text + "' is a value, not a function", note);
            else
                error(Code::UnknownFunction, e.op_range, "unknown function '" + e.text + "'", note);
            return {};
        }
        // Positional arguments come first.
        bool seen_keyword = false;
        for (ExprId c : e.children) {
            const Expr& a = s_.ast.at(c);
            if (a.kind == ExprKind::Keyword) {
                seen_keyword = true;
            } else if (seen_keyword) {
                error(Code::PositionalAfterKeyword, a.range, "positional argument after a keyword argument");
                return {};
            }
        }
        detail::WrittenArguments args = detail::written_arguments(s_.ast, e);
        const auto& specs = detail::keywords(fn->kind);
        // Keyword names, duplicates.
        for (std::size_t i = 0; i < args.keyword.size(); ++i) {
            const std::string& k = args.keyword[i].first;
            const Expr& kw = s_.ast.at(e.children[args.positional.size() + i]);
            if (std::none_of(specs.begin(), specs.end(), [&](const auto& sp) { return sp.name == k; })) {
                std::vector<std::string> names;
                for (const auto& sp : specs) names.emplace_back(sp.name);
                std::string takes = names.empty() ? e.text + "() takes no keyword arguments"
                                                  : "unknown keyword argument '" + k + "' for " + e.text + "()";
                std::string note = did_you_mean(k, names);
                if (note.empty() && !names.empty()) {
                    note = e.text + "() takes";
                    for (const auto& n : names) note += " " + n + "=";
                }
                error(Code::UnknownKeyword, kw.op_range, takes, note);
                return {};
            }
            for (std::size_t j = 0; j < i; ++j)
                if (args.keyword[j].first == k) {
                    error(Code::DuplicateKeyword, kw.op_range, "keyword argument '" + k + "' is given twice");
                    return {};
                }
        }
        Arguments& slots = checked(id).args;
        switch (fn->kind) {
            case FunctionKind::Binary: return binary_call(e, args, fn->binary, slots);
            case FunctionKind::Unary: return unary_call(e, args, fn->unary, slots);
            case FunctionKind::Load:
            case FunctionKind::Render: return file_call(e, args, fn->kind, slots);
            case FunctionKind::Translate:
            case FunctionKind::Crop:
            case FunctionKind::Reformat: return place_call(e, args, fn->kind, slots);
            case FunctionKind::Flatten:
            case FunctionKind::Tidy:
            case FunctionKind::Deepen:
            case FunctionKind::Zover: return depth_call(e, args, fn->kind, slots);
        }
        return {};
    }

    // flatten(D), tidy(D), deepen(X) or deepen(X, z), zover(A, B).
    Value depth_call(const Expr& e, const detail::WrittenArguments& args, FunctionKind kind, Arguments& slots) {
        const std::string what = e.text + "()";
        if (kind == FunctionKind::Zover) {
            if (!count(e, args, 2, "zover(A, B): per pixel the nearer of A and B over the farther")) return {};
            slots.a = args.positional[0];
            slots.b = args.positional[1];
            Value a = z_operand(slots.a, what, " as its first argument");
            Value b = z_operand(slots.b, what, " as its second argument");
            if (a.type != Type::Image || b.type != Type::Image) return {};
            return {Type::Image, false, 0, true};
        }
        if (kind != FunctionKind::Deepen) {
            if (!count(e, args, 1, e.text + "(D)")) return {};
            slots.x = args.positional[0];
            if (deep_operand(slots.x, what, "").type != Type::Deep) return {};
            return kind == FunctionKind::Flatten ? Value{Type::Image, false, 0, true} : Value{Type::Deep};
        }
        if (args.positional.size() != 1 && !count(e, args, 2, "deepen(X) or deepen(X, z)")) return {};
        slots.x = args.positional[0];
        if (args.positional.size() == 1)
            return z_operand(slots.x, what, "").type == Type::Image ? Value{Type::Deep} : Value{};
        slots.parameter = args.positional[1];
        Value x = image_operand(slots.x, what, " as its first argument");
        Value z = number_operand(slots.parameter, what, " as its second argument (z)");
        if (z.type == Type::Number && !z.per_frame && !(std::isfinite(z.constant) && z.constant >= 0)) {
            error(Code::OutOfRange, s_.ast.at(slots.parameter).range,
                  "deepen's z must be a finite depth >= 0, got " + std::to_string(z.constant));
            return {};
        }
        return x.type == Type::Image && z.type == Type::Number ? Value{Type::Deep} : Value{};
    }

    // translate(X, dx, dy), crop(X, x0, y0, x1, y1), reformat(X, width, height, filter=, resize=).
    Value place_call(const Expr& e, const detail::WrittenArguments& args, FunctionKind kind, Arguments& slots) {
        const detail::PlaceSpec& spec = detail::place_spec(kind);
        if (!count(e, args, spec.numbers.size() + 1, std::string(spec.signature))) return {};
        slots.x = args.positional[0];
        const std::string what = e.text + "()";
        bool ok = image_operand(args.positional[0], what, " as its first argument").type == Type::Image;
        std::vector<double> constants;
        for (std::size_t i = 0; i < spec.numbers.size(); ++i) {
            const ExprId id = args.positional[i + 1];
            slots.numbers.at(i) = id;
            Value v = number_operand(id, what, " as argument " + std::to_string(i + 2) + " (" +
                                                   std::string(spec.numbers[i]) + ")");
            ok = ok && v.type == Type::Number;
            if (v.type != Type::Number || v.per_frame) continue;
            constants.push_back(v.constant);
            if (std::string problem = detail::place_problem(kind, i, v.constant); !problem.empty()) {
                error(Code::OutOfRange, s_.ast.at(id).range, problem);
                ok = false;
            }
        }
        if (ok && kind == FunctionKind::Crop && constants.size() == 4 &&
            (constants[2] < constants[0] || constants[3] < constants[1])) {
            error(Code::OutOfRange, e.range, "crop's box is inverted: x1 must be >= x0 and y1 >= y0",
                  "the box is [x0, x1) x [y0, y1), y downward from the top of the frame");
            ok = false;
        }
        for (const auto& kw : args.keyword) ok = place_keyword(e, kw.first, kw.second, slots) && ok;
        return ok ? Value{Type::Image} : Value{};
    }

    // reformat's filter= and resize=: strings from a fixed set, a typo suggested.
    bool place_keyword(const Expr& call, const std::string& k, ExprId id, Arguments& slots) {
        const Expr& v = s_.ast.at(id);
        (k == "filter" ? slots.filter : slots.resize) = id;
        if (v.kind != ExprKind::String) {
            error(Code::TypeMismatch, v.range, k + "= of " + call.text + "() needs a string in quotes");
            return false;
        }
        const std::vector<std::string> names = k == "filter" ? detail::filter_names() : detail::resize_names();
        if (std::find(names.begin(), names.end(), v.text) != names.end()) {
            expr(id);
            return true;
        }
        std::string note = did_you_mean(v.text, names);
        if (note.empty()) {
            note = k + ":";
            for (const auto& n : names) note += " " + n;
        }
        error(Code::BadArgumentValue, v.range, "unknown " + k + " \"" + v.text + "\"", note);
        return false;
    }

    bool count(const Expr& e, const detail::WrittenArguments& args, std::size_t n, const std::string& signature) {
        if (args.positional.size() == n) return true;
        SourceRange where = args.positional.size() > n ? s_.ast.at(args.positional[n]).range : e.range;
        error(Code::ArgumentCount, where,
              e.text + "() takes " + std::to_string(n) + (n == 1 ? " argument" : " arguments") + ", got " +
                  std::to_string(args.positional.size()),
              "write " + signature);
        for (ExprId c : args.positional) expr(c);
        return false;
    }

    Value binary_call(const Expr& e, const detail::WrittenArguments& args, BinaryOp op, Arguments& slots) {
        if (!count(e, args, 2, e.text + "(A, B): " + std::string(info(op).formula))) return {};
        slots.a = args.positional[0];
        slots.b = args.positional[1];
        std::string what = e.text + "()";
        Value a = any_image_operand(args.positional[0], what, " as its first argument");
        Value b = any_image_operand(args.positional[1], what, " as its second argument");
        return binary_value(e, op, what, a, b);
    }

    Value unary_call(const Expr& e, const detail::WrittenArguments& args, UnaryOp op, Arguments& slots) {
        const UnaryOpInfo& row = info(op);
        if (!count(e, args, 2, e.text + "(X, " + std::string(row.parameter) + ")")) return {};
        slots.x = args.positional[0];
        slots.parameter = args.positional[1];
        std::string what = e.text + "()";
        Value x = image_operand(args.positional[0], what, " as its first argument");
        Value p = number_operand(args.positional[1], what, " as its second argument (" + std::string(row.parameter) + ")");
        // The range is checked even when X is in error: the two problems are independent.
        if (p.type == Type::Number && !p.per_frame) {
            std::string problem = detail::range_problem(op, p.constant);
            if (!problem.empty()) {
                error(Code::OutOfRange, s_.ast.at(args.positional[1]).range, problem);
                return {};
            }
        }
        if (x.type != Type::Image || p.type != Type::Number) return {};
        return {Type::Image};
    }

    Value file_call(const Expr& e, const detail::WrittenArguments& args, FunctionKind kind, Arguments& slots) {
        const char* what = kind == FunctionKind::Load ? "load(\"file\", colorspace=\"sRGB\")"
                                                      : "render(\"scene.json\", pass=\"color\", objects=[\"Name\"])";
        if (!count(e, args, 1, what)) return {};
        slots.path = args.positional[0];
        bool ok = true;
        Value path = expr(args.positional[0]);
        if (path.type != Type::String && path.type != Type::Error) {
            error(Code::TypeMismatch, s_.ast.at(args.positional[0]).range,
                  e.text + "() needs a file name in quotes, found " + std::string(type_name(path.type)));
            ok = false;
        }
        for (const auto& kw : args.keyword) {
            const auto& specs = detail::keywords(kind);
            auto spec = std::find_if(specs.begin(), specs.end(), [&](const auto& sp) { return sp.name == kw.first; });
            ok = keyword_value(e, kw.first, spec->kind, kw.second) && ok;
            slots.*spec->slot = kw.second;
        }
        if (!ok) return {};
        if (kind == FunctionKind::Render) {
            const std::string pass = slots.pass >= 0 ? s_.ast.at(slots.pass).text : "color";
            if (pass == "deep") return {Type::Deep};
            return {Type::Image, false, 0, pass == "depth"};
        }
        return deep_file(slots.path) ? Value{Type::Deep} : Value{Type::Image, false, 0, true};
    }

    // Whether load()'s file is a deep EXR, looked at now (frame-numbered: the first frame's);
    // a file not there yet is taken as flat, and reading it says so if it is not.
    bool deep_file(ExprId path) const {
        if (path < 0 || s_.ast.at(path).kind != ExprKind::String) return false;
        std::string file = s_.ast.at(path).text;
        if (s_.options.frames) file = expand_frame(file, s_.options.first_frame);
        if (!s_.base_dir.empty() && !std::filesystem::path(file).is_absolute())
            file = (std::filesystem::path(s_.base_dir) / file).string();
        try {
            return comp::is_deep_exr(file);
        } catch (const IoError&) {
            return false;  // a header no reader opens: reading it says why
        }
    }

    bool keyword_value(const Expr& call, const std::string& k, detail::KeywordSpec::Kind kind, ExprId id) {
        using K = detail::KeywordSpec::Kind;
        const Expr& v = s_.ast.at(id);
        std::string where = k + "= of " + call.text + "()";
        switch (kind) {
            case K::String:
                if (v.kind != ExprKind::String) {
                    error(Code::TypeMismatch, v.range, where + " needs a string in quotes");
                    return false;
                }
                if (k == "pass" && !raster::find_pass(v.text)) {
                    std::vector<std::string> passes;
                    for (auto p : {raster::Pass::Color, raster::Pass::Shadow, raster::Pass::Matte, raster::Pass::Depth,
                                   raster::Pass::Deep})
                        passes.emplace_back(raster::pass_name(p));
                    std::string note = did_you_mean(v.text, passes);
                    if (note.empty()) {
                        note = "passes:";
                        for (const auto& p : passes) note += " " + p;
                    }
                    error(Code::BadArgumentValue, v.range, "unknown pass \"" + v.text + "\"", note);
                    return false;
                }
                expr(id);  // a string: recorded, nothing to report
                return true;
            case K::StringList:
                if (v.kind != ExprKind::List) {
                    error(Code::TypeMismatch, v.range, where + " needs a list of names, e.g. [\"Planet\"]");
                    return false;
                }
                for (ExprId item : v.children)
                    if (s_.ast.at(item).kind != ExprKind::String) {
                        error(Code::TypeMismatch, s_.ast.at(item).range, where + " needs names in quotes");
                        return false;
                    }
                expr(id);  // a list of strings: recorded, nothing to report
                return true;
            case K::Count: {
                Value n = expr(id);
                if (n.type != Type::Number) {
                    if (n.type != Type::Error)
                        error(Code::TypeMismatch, v.range, where + " needs a number, found " + std::string(type_name(n.type)));
                    return false;
                }
                // The one limit the renderer holds a scene's and a request's samples to, so
                // that what passes here (and --check) also renders.
                constexpr int most = raster::max_samples;
                if (n.per_frame || n.constant < 1 || n.constant > most || n.constant != std::floor(n.constant)) {
                    error(Code::BadArgumentValue, v.range,
                          where + " must be a whole number from 1 to " + std::to_string(most) + " (not per frame)");
                    return false;
                }
                return true;
            }
        }
        return false;
    }

    void check_result_and_saves() {
        if (s_.result >= 0) {
            const auto& si = s_.statements[std::size_t(s_.result)];
            const auto& st = s_.ast.statements[std::size_t(s_.result)];
            if (si.type == Type::Number)
                error(Code::ResultNotImage, st.range, "the script's result (its last statement) is a number",
                      "the last statement must be an image; numbers are parameters");
        }
        for (const auto& name : s_.options.saves) {
            Reference& saved = s_.checked.saves.emplace_back();
            int i = s_.find(name);
            if (i >= 0) {
                saved = {Reference::Kind::Statement, i};
                if (s_.statements[std::size_t(i)].type == Type::Number)
                    command_line(Code::ResultNotImage, "--save " + name + ": '" + name + "' is a number, not an image");
                continue;  // a deep value is saved as a deep EXR (save_is_deep)
            }
            if (auto it = inputs_.find(name); it != inputs_.end()) {
                saved = {Reference::Kind::Input, it->second};
                continue;
            }
            std::vector<std::string> names = visible(int(s_.ast.statements.size()));
            command_line(Code::UnknownCommandLineName, "--save " + name + ": the script defines no '" + name + "'",
                         did_you_mean(name, names));
        }
    }

    void liveness() {
        std::vector<bool>& used = s_.input_used;
        used.assign(s_.options.inputs.size(), false);
        if (s_.result >= 0) s_.statements[std::size_t(s_.result)].live = true;
        for (const auto& name : s_.options.saves) {
            int i = s_.find(name);
            if (i >= 0) s_.statements[std::size_t(i)].live = true;
            if (auto it = inputs_.find(name); it != inputs_.end()) used[std::size_t(it->second)] = true;
        }
        // Names are defined before use, so one backward pass settles it.
        for (std::size_t i = s_.ast.statements.size(); i-- > 0;) {
            if (!s_.statements[i].live) continue;
            for (int r : refs_[i]) s_.statements[std::size_t(r)].live = true;
            for (int r : input_refs_[i]) used[std::size_t(r)] = true;
        }
    }

    // The calls the evaluator reads files, renders and checks ranges for, in source order.
    void collect_live_calls() {
        for (std::size_t i = 0; i < s_.ast.statements.size(); ++i)
            if (s_.statements[i].live && is_image(s_.statements[i].type))
                collect_calls(s_.ast.statements[i].expr);
    }
    void collect_calls(ExprId id) {
        if (id < 0) return;
        const Expr& e = s_.ast.at(id);
        if (e.kind == ExprKind::Call) s_.checked.live_calls.push_back(id);
        for (ExprId c : e.children) collect_calls(c);
    }

    void warn_unused() {
        for (std::size_t i = 0; i < s_.ast.statements.size(); ++i) {
            if (s_.statements[i].live) continue;
            const Statement& st = s_.ast.statements[i];
            if (st.name.empty())
                error(Code::UnusedStatement, st.range, "this statement's value is never used",
                      "only the last statement is the script's result");
            else
                error(Code::UnusedStatement, st.name_range, "'" + st.name + "' is defined but never used",
                      "use it, --save it, or remove it");
        }
        for (std::size_t i = 0; i < s_.options.inputs.size(); ++i)
            if (!s_.input_used[i])
                command_line(Code::UnusedInput, "input '" + s_.options.inputs[i] + "' is never used by the script");
    }

    Script& s_;
    int current_ = 0;
    int errors_ = 0;
    std::map<std::string, int, std::less<>> inputs_;
    std::map<std::string, int, std::less<>> defined_;    // statements so far
    std::vector<std::vector<int>> refs_;        // statement -> statements it names
    std::vector<std::vector<int>> input_refs_;  // statement -> inputs it names
};

}  // namespace

Script compile(std::string text, std::string source_name, CompileOptions options, std::string base_dir) {
    Script s;
    s.source = Source(std::move(text), std::move(source_name));
    s.options = std::move(options);
    s.base_dir = std::move(base_dir);
    s.ast = parse(s.source, s.diagnostics);
    s.statements.resize(s.ast.statements.size());
    s.checked.exprs.resize(s.ast.nodes.size());
    Checker(s).run();
    // Source order; command-line diagnostics last.
    std::stable_sort(s.diagnostics.begin(), s.diagnostics.end(), [](const Diagnostic& a, const Diagnostic& b) {
        if (a.has_range != b.has_range) return a.has_range;
        return a.has_range && a.range.begin < b.range.begin;
    });
    return s;
}

// Scripts are written by hand: 16 MiB is far beyond any real one, and bounds what a mistaken
// path (a huge image named as the script) costs before the parser rejects it.
constexpr std::size_t max_script_bytes = std::size_t(16) << 20;

Script compile_file(const std::string& path, CompileOptions options) {
    // Only a regular file, read without blocking: a FIFO or /dev/zero given as the script
    // fails at once with an IoError naming it.
    std::string text = comp::read_file(path, max_script_bytes, "script");
    std::string dir = std::filesystem::path(path).parent_path().string();
    return compile(text, path, std::move(options), dir);
}

}  // namespace comp::expr

// The check phase: names, types, arity, keyword arguments, ranges, `frame`, liveness.
// Tests match codes and positions; the wording is checked only where it is the point.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "comp/expr/script.h"
#include "support/files.h"

namespace expr = comp::expr;
using comp::test::slurp;

namespace {

expr::Script compile(const std::string& text, std::vector<std::string> inputs = {"A", "B", "C"},
                     bool frames = false, std::vector<std::string> saves = {}) {
    expr::CompileOptions o;
    o.inputs = std::move(inputs);
    o.saves = std::move(saves);
    o.frames = frames;
    return expr::compile(text, "test.comp", o);
}

std::string id(const expr::Diagnostic& d) { return std::string(expr::info(d.code).id); }

std::string codes(const expr::Script& s) {
    std::string out;
    for (const auto& d : s.diagnostics) out += (out.empty() ? "" : " ") + id(d);
    return out;
}

const expr::Diagnostic& first_error(const expr::Script& s) {
    for (const auto& d : s.diagnostics)
        if (d.severity == expr::Severity::Error) return d;
    static const expr::Diagnostic none = expr::make_command_line_diagnostic(expr::Code::EmptyScript, "none");
    ADD_FAILURE() << "no error in:\n" << s.source.text();
    return none;
}

struct Case {
    const char* text;
    const char* code;
    int line, column;
};

}  // namespace

TEST(ExprCheck, ValidScriptsHaveNoDiagnostics) {
    for (const char* text : {
             "D = (A in C) over B",
             "t = .25; X = dissolve(A, t) plus dissolve(B, 1 - t) over C",
             "k = 2 * (0.5 - 0.25); darken(A, k) over opaque(B, 1) over C",
             "dst_atop(A, B) xor clear(B, C) under src(A, dst(B, C)) over dst_in(A, dst_out(B, C))",
             "X = A over B\nY = X in C\nY held-out-by X",
             "darken(A, 1.5) over B over C",  // phi above 1 brightens: allowed
         }) {
        expr::Script s = compile(text);
        EXPECT_TRUE(s.diagnostics.empty()) << text << "\n" << s.format_diagnostics();
    }
}

TEST(ExprCheck, SemanticErrorsHaveCodesAndPositions) {
    const Case cases[] = {
        {"D = A over Plannet", "E201", 1, 12},
        {"D = A over E\nE = B", "E201", 1, 12},
        {"X = darken", "E201", 1, 5},
        {"D = ovr(A, B)", "E202", 1, 5},
        {"D = A(B)", "E202", 1, 5},
        {"X = A\nX = B over X", "E203", 2, 1},
        {"A = B over C", "E203", 1, 1},
        {"darken = A over B", "E204", 1, 1},
        {"frame = 3\nA", "E204", 1, 1},
        {"D = over(A, B, C)", "E205", 1, 16},
        {"D = darken(A)", "E205", 1, 5},
        {"D = A over 0.5", "E206", 1, 12},
        {"D = darken(0.5, A)", "E206", 1, 12},
        {"D = darken(A, B)", "E206", 1, 15},
        {"t = A + 1\nB", "E206", 1, 5},
        {"D = A over \"file.exr\"", "E206", 1, 12},
        {"D = load(A)", "E206", 1, 10},
        {"D = render(\"s.json\", objects=\"Planet\")", "E206", 1, 30},
        {"D = load(\"a.exr\", colourspace=\"sRGB\")", "E207", 1, 19},
        {"D = darken(A, 0.5, colorspace=\"x\")", "E207", 1, 20},
        {"D = load(\"a.exr\", colorspace=\"a\", colorspace=\"b\")", "E208", 1, 35},
        {"D = dissolve(A, 1.5)", "E209", 1, 17},
        {"D = opaque(A, -0.1)", "E209", 1, 15},
        {"D = darken(A, -1)", "E209", 1, 15},
        {"D = darken(A, 1e308 * 10)", "E209", 1, 15},
        {"D = dissolve(A, frame / 10)", "E210", 1, 17},
        {"t = 1 / (2 - 2)\nA", "E211", 1, 9},
        {"D = render(\"s.json\", pass=\"colour\")", "E212", 1, 27},
        {"D = render(\"s.json\", samples=0)", "E212", 1, 30},
        {"D = render(\"s.json\", samples=2.5)", "E212", 1, 30},
        {"D = load(colorspace=\"sRGB\", \"a.exr\")", "E213", 1, 29},
        {"x = 1 + 2", "E214", 1, 1},
    };
    for (const auto& c : cases) {
        expr::Script s = compile(c.text);
        EXPECT_FALSE(s.ok()) << c.text;
        const auto& d = first_error(s);
        EXPECT_EQ(id(d), c.code) << c.text << "\n" << s.format_diagnostics();
        EXPECT_EQ(d.line, c.line) << c.text << "\n" << s.format_diagnostics();
        EXPECT_EQ(d.column, c.column) << c.text << "\n" << s.format_diagnostics();
    }
}

TEST(ExprCheck, ArgumentCountNamesTheExtraArgument) {
    expr::Script s = compile("D = over(A, B, C)");
    // C is an image, so the count is the problem: E205 at the third argument.
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(id(first_error(s)), "E205");
    EXPECT_EQ(first_error(s).column, 16);
}

TEST(ExprCheck, UndefinedNamesGetSuggestions) {
    expr::Script s = compile("Planet2 = A over B\nD = Plant2 over C", {"A", "B", "C"});
    ASSERT_EQ(s.diagnostics.size(), 1u);
    EXPECT_EQ(s.diagnostics[0].note, "did you mean 'Planet2'?");
    s = compile("D = A ovr B");
    EXPECT_EQ(s.diagnostics.at(0).note, "did you mean 'over'?");
    s = compile("D = disolve(A, 0.5)");
    EXPECT_EQ(s.diagnostics.at(0).note, "did you mean 'dissolve'?");
    s = compile("D = load(\"a.exr\", colorspac=\"sRGB\")");
    EXPECT_EQ(s.diagnostics.at(0).note, "did you mean 'colorspace'?");
    s = compile("D = render(\"a.json\", pass=\"shadw\")");
    EXPECT_EQ(s.diagnostics.at(0).note, "did you mean 'shadow'?");
    s = compile("D = A over b");
    EXPECT_EQ(s.diagnostics.at(0).note, "did you mean 'B'?");
}

TEST(ExprCheck, ImagePlusNumberIsATypeErrorBothWays) {
    expr::Script s = compile("D = A + B");
    EXPECT_EQ(codes(s), "E206 E206");
    s = compile("t = 0.5\nD = t over A");
    EXPECT_EQ(codes(s), "E206");
    EXPECT_NE(s.diagnostics[0].message.find("needs an image on its left, found a number"), std::string::npos);
}

TEST(ExprCheck, ReportsSeveralErrorsAcrossStatements) {
    expr::Script s = compile("X = A over Q\nY = darken(B, 2, 3)\nZ = C over )\nW = dissolve(A, 7)");
    EXPECT_EQ(codes(s), "E201 E205 E104 E209") << s.format_diagnostics();
}

TEST(ExprCheck, ABrokenStatementDoesNotCascade) {
    // X did not parse; its later uses must not be reported as undefined.
    expr::Script s = compile("X = A over )\nY = X over B\nY");
    EXPECT_EQ(codes(s), "E104");
}

TEST(ExprCheck, FrameIsAPerFrameNumberWithFrames) {
    expr::Script s = compile("t = (frame - 1) / 47\nk = 0.5\nO = dissolve(A, t) plus dissolve(B, 1 - t)", {"A", "B"}, true);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    EXPECT_EQ(s.statements[0].type, expr::Type::Number);
    EXPECT_TRUE(s.statements[0].per_frame);
    EXPECT_FALSE(s.statements[1].per_frame);
    EXPECT_DOUBLE_EQ(s.statements[1].value, 0.5);
    EXPECT_EQ(s.statements[2].type, expr::Type::Image);
    expr::Evaluator ev(s);
    EXPECT_DOUBLE_EQ(ev.number(0, 1), 0.0);
    EXPECT_DOUBLE_EQ(ev.number(0, 48), 1.0);
    EXPECT_DOUBLE_EQ(ev.number(0, 24), 23.0 / 47.0);
    EXPECT_NO_THROW(ev.check_frame(48));
    // Frame 49 would dissolve by 48/47 > 1: an error found per frame, with the position.
    try {
        ev.check_frame(49);
        FAIL() << "expected a range error at frame 49";
    } catch (const expr::ScriptError& e) {
        ASSERT_FALSE(e.diagnostics().empty());
        EXPECT_EQ(id(e.diagnostics()[0]), "E209");
        EXPECT_EQ(e.diagnostics()[0].line, 3);
        EXPECT_EQ(e.diagnostics()[0].column, 17);
        EXPECT_NE(std::string(e.what()).find("at frame 49"), std::string::npos) << e.what();
    }
}

TEST(ExprCheck, UnusedStatementsAndInputsAreWarnings) {
    expr::Script s = compile("X = A over B\nY = B in C\nX", {"A", "B", "C", "D"});
    EXPECT_TRUE(s.ok());
    EXPECT_EQ(codes(s), "W302 W301 W301") << s.format_diagnostics();  // C feeds only Y; D nothing
    EXPECT_EQ(s.diagnostics[0].line, 2);
    EXPECT_FALSE(s.diagnostics[1].has_range);  // about the command line
    EXPECT_EQ(s.input_used, (std::vector<bool>{true, true, false, false}));
    // --save Y makes Y (and C) used.
    s = compile("X = A over B\nY = B in C\nX", {"A", "B", "C"}, false, {"Y"});
    EXPECT_TRUE(s.diagnostics.empty()) << s.format_diagnostics();
    s = compile("A over B\nB over C", {"A", "B", "C"});
    EXPECT_EQ(codes(s), "W302 W301");  // the bare first statement, and A, which only it used
}

TEST(ExprCheck, CommandLineNamesAreChecked) {
    expr::Script s = compile("A over B", {"A", "B"}, false, {"Q"});
    EXPECT_EQ(codes(s), "E215");
    s = compile("A", {"A", "over"});
    EXPECT_EQ(codes(s), "E216");
    s = compile("A", {"A", "2x"});
    EXPECT_EQ(codes(s), "E216");
    s = compile("t = 2\nA", {"A"}, false, {"t"});
    EXPECT_EQ(codes(s), "E214");
}

// The checked form: every name knows what it refers to, every operation its function and
// its arguments by role, every number its lifetime and (when constant) its value.
TEST(ExprCheck, TheCheckedFormResolvesNamesAndCalls) {
    expr::Script s = compile("t = 0.25 * 2\nX = dissolve(A, t)\nY = X over B\nY plus dissolve(C, frame / 10)",
                             {"A", "B", "C"}, true);
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    using Kind = expr::Reference::Kind;
    const expr::CheckedExpr& t = s.checked.at(s.ast.statements[0].expr);
    EXPECT_EQ(t.type, expr::Type::Number);
    EXPECT_EQ(t.lifetime, expr::Lifetime::Constant);
    EXPECT_DOUBLE_EQ(t.value, 0.5);

    const expr::CheckedExpr& x = s.checked.at(s.ast.statements[1].expr);
    ASSERT_TRUE(x.function.has_value());
    EXPECT_EQ(x.function->kind, expr::FunctionKind::Unary);
    EXPECT_EQ(x.function->unary, comp::UnaryOp::Dissolve);
    EXPECT_EQ(x.type, expr::Type::Image);
    EXPECT_EQ(x.lifetime, expr::Lifetime::Image);
    EXPECT_EQ(s.checked.at(x.args.x).refers.kind, Kind::Input);
    EXPECT_EQ(s.checked.at(x.args.x).refers.index, 0);  // A
    const expr::CheckedExpr& p = s.checked.at(x.args.parameter);
    EXPECT_EQ(p.refers.kind, Kind::Statement);
    EXPECT_EQ(p.refers.index, 0);  // t
    EXPECT_EQ(p.lifetime, expr::Lifetime::Constant);
    EXPECT_DOUBLE_EQ(p.value, 0.5);

    // `X over B` and `over(X, B)` resolve alike.
    const expr::CheckedExpr& y = s.checked.at(s.ast.statements[2].expr);
    ASSERT_TRUE(y.function.has_value());
    EXPECT_EQ(y.function->kind, expr::FunctionKind::Binary);
    EXPECT_EQ(y.function->binary, comp::BinaryOp::Over);
    EXPECT_EQ(s.checked.at(y.args.a).refers.kind, Kind::Statement);
    EXPECT_EQ(s.checked.at(y.args.a).refers.index, 1);  // X
    EXPECT_EQ(s.checked.at(y.args.b).refers.index, 1);  // B, the second input

    // A number that depends on `frame` is folded per frame.
    const expr::CheckedExpr& last = s.checked.at(s.ast.statements[3].expr);
    const expr::CheckedExpr& fade = s.checked.at(last.args.b);
    const expr::CheckedExpr& sigma = s.checked.at(fade.args.parameter);
    EXPECT_EQ(sigma.lifetime, expr::Lifetime::PerFrame);
    EXPECT_EQ(s.checked.at(s.ast.at(fade.args.parameter).children[0]).refers.kind, Kind::Frame);
    // The live calls, in source order: the two dissolves.
    ASSERT_EQ(s.checked.live_calls.size(), 2u);
    EXPECT_EQ(s.checked.live_calls[0], s.ast.statements[1].expr);
    EXPECT_EQ(s.checked.live_calls[1], last.args.b);
}

TEST(ExprCheck, TheCheckedFormGivesKeywordArgumentsTheirSlots) {
    expr::Script s = compile("R = render(\"s.json\", samples=2 * 2, pass=\"matte\")\nP = load(\"p.exr\")\nR over P",
                             {}, false, {"P"});
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    const expr::CheckedExpr& r = s.checked.at(s.ast.statements[0].expr);
    ASSERT_TRUE(r.function.has_value());
    EXPECT_EQ(r.function->kind, expr::FunctionKind::Render);
    EXPECT_EQ(s.ast.at(r.args.path).text, "s.json");
    EXPECT_EQ(s.ast.at(r.args.pass).text, "matte");
    EXPECT_DOUBLE_EQ(s.checked.at(r.args.samples).value, 4.0);
    EXPECT_EQ(r.args.objects, -1);
    EXPECT_EQ(r.args.lights, -1);
    const expr::CheckedExpr& p = s.checked.at(s.ast.statements[1].expr);
    EXPECT_EQ(p.function->kind, expr::FunctionKind::Load);
    EXPECT_EQ(p.args.colorspace, -1);
    // --save P names statement 1.
    ASSERT_EQ(s.checked.saves.size(), 1u);
    EXPECT_EQ(s.checked.saves[0].kind, expr::Reference::Kind::Statement);
    EXPECT_EQ(s.checked.saves[0].index, 1);
}

// What --colorspace NAME=CS asks of a script: whether NAME is a `NAME = load(...)` statement.
TEST(ExprCheck, IsLoadStatementAnswersForLoadStatementsOnly) {
    expr::Script s = compile("P = load(\"p.exr\")\nQ = darken(load(\"q.exr\"), 1)\nP over Q over A", {"A"});
    ASSERT_TRUE(s.ok()) << s.format_diagnostics();
    EXPECT_TRUE(s.is_load_statement("P"));
    EXPECT_FALSE(s.is_load_statement("Q"));  // a load inside another call
    EXPECT_FALSE(s.is_load_statement("A"));  // an input
    EXPECT_FALSE(s.is_load_statement("Z"));  // nothing
    // Answered for a script with errors too: the call is a load(), however wrong its arguments.
    s = compile("P = load(1, 2)\nP over A", {"A"});
    EXPECT_FALSE(s.ok());
    EXPECT_TRUE(s.is_load_statement("P"));
    s = compile("P = load(\nP over A", {"A"});  // did not parse
    EXPECT_FALSE(s.is_load_statement("P"));
}

// One number evaluator, one division rule: a division by a constant zero is an error when the
// script is compiled; one that is zero only at some frame gives inf or nan there, which the
// range check reports at that frame, and only where a parameter uses it.
TEST(ExprCheck, DivisionByZeroIsACompileErrorWhenConstantAndARangeErrorPerFrame) {
    EXPECT_EQ(codes(compile("t = 1 / (2 - 2)\ndissolve(A, t)", {"A"})), "E211");
    EXPECT_EQ(codes(compile("dissolve(A, 0 / 0)", {"A"})), "E211");
    expr::Script s = compile("t = 1 / (frame - 1)\nu = frame / 0\ndissolve(A, t)\n", {"A"}, true);
    EXPECT_EQ(codes(s), "W302") << s.format_diagnostics();  // u is unused: per frame, not an error
    expr::Evaluator ev(s);
    EXPECT_DOUBLE_EQ(ev.number(0, 2), 1.0);
    EXPECT_EQ(ev.number(0, 1), std::numeric_limits<double>::infinity());
    EXPECT_TRUE(std::isnan(ev.number(1, 0)));
    EXPECT_NO_THROW(ev.check_frame(2));
    try {
        ev.check_frame(1);
        FAIL() << "expected a range error at frame 1";
    } catch (const expr::ScriptError& e) {
        ASSERT_EQ(e.diagnostics().size(), 1u);
        EXPECT_EQ(id(e.diagnostics()[0]), "E209");
        EXPECT_EQ(e.diagnostics()[0].message, "dissolve's sigma must be a finite number, got inf at frame 1");
    }
}

TEST(ExprCheck, EveryCodeIsInTheTableWithAUniqueId) {
    std::vector<std::string> ids;
    for (const auto& c : expr::codes()) {
        EXPECT_EQ(&expr::info(c.code), &c);
        for (const auto& other : ids) EXPECT_NE(other, c.id);
        ids.emplace_back(c.id);
    }
    EXPECT_EQ(ids.size(), std::size_t(expr::Code::UnusedStatement) + 1);
}

// Each code is documented, and each script-level error has a script in the bad corpus (the
// command-line ones, E215 and E216, are tested in cli_test and above).
TEST(ExprCheck, EveryCodeIsDocumentedAndEveryScriptErrorHasACorpusScript) {
    std::filesystem::path root(COMP_SOURCE_DIR);
    std::string doc = slurp(root / "docs" / "language.md");
    std::string expects;
    for (const auto& e : std::filesystem::directory_iterator(root / "tests" / "data" / "scripts" / "bad"))
        expects += slurp(e.path()).substr(0, 15) + "\n";
    for (const auto& c : expr::codes()) {
        std::string id(c.id);
        EXPECT_NE(doc.find("| " + id + " |"), std::string::npos) << id << " is missing from docs/language.md";
        if (c.severity == expr::Severity::Error && c.code != expr::Code::UnknownCommandLineName &&
            c.code != expr::Code::BadBindingName) {
            EXPECT_NE(expects.find("# expect: " + id), std::string::npos) << "no bad script expects " << id;
        }
    }
}

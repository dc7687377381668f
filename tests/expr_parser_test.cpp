// The parser: precedence, left associativity, every operator in both spellings, the seed
// examples from Porter & Duff, syntax error codes with positions, recovery, and limits.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "comp/expr/ast.h"
#include "comp/expr/script.h"
#include "comp/ops.h"

namespace expr = comp::expr;

namespace {

struct Parsed {
    expr::Source source;
    expr::Ast ast;
    std::vector<expr::Diagnostic> diagnostics;
};

Parsed parse(const std::string& text) {
    Parsed p;
    p.source = expr::Source(text, "test.comp");
    p.ast = expr::parse(p.source, p.diagnostics);
    return p;
}

// The canonical tree of the last statement.
std::string tree(const std::string& text) {
    Parsed p = parse(text);
    EXPECT_TRUE(p.diagnostics.empty()) << expr::format(p.diagnostics, p.source);
    if (p.ast.statements.empty()) return "<none>";
    return expr::to_string(p.ast, p.ast.statements.back());
}

std::string id(const expr::Diagnostic& d) { return std::string(expr::info(d.code).id); }

}  // namespace

TEST(ExprParser, SeedExamplesParseToTheExpectedTrees) {
    EXPECT_EQ(tree("D = (A in C) over B"), "D = (over (in A C) B)");
    EXPECT_EQ(tree("Foreground = FrgdGrass over Rock over Fence over Shadow over BkgdGrass"),
              "Foreground = (over (over (over (over FrgdGrass Rock) Fence) Shadow) BkgdGrass)");
    EXPECT_EQ(tree("GlossyRoad = Puddle over (PostReflection atop (PlantReflection atop Road))"),
              "GlossyRoad = (over Puddle (atop PostReflection (atop PlantReflection Road)))");
    EXPECT_EQ(tree("Image2 = (FFire plus (BFire out Planet)) over darken(Planet, .8) over Stars"),
              "Image2 = (over (over (plus FFire (out BFire Planet)) (darken Planet 0.8)) Stars)");
}

TEST(ExprParser, AllCompositingOperatorsShareOnePrecedenceAndAssociateLeft) {
    EXPECT_EQ(tree("FFire plus BFire out Planet"), "(out (plus FFire BFire) Planet)");
    EXPECT_EQ(tree("A in B over C"), "(over (in A B) C)");
    EXPECT_EQ(tree("A over B in C"), "(in (over A B) C)");
    EXPECT_EQ(tree("A xor B atop C under D"), "(dst_over (atop (xor A B) C) D)");
    EXPECT_EQ(tree("A over (B in C)"), "(over A (in B C))");
}

TEST(ExprParser, ArithmeticBindsTighterThanCompositingAndFollowsSchoolRules) {
    EXPECT_EQ(tree("1 + 2 * 3"), "(+ 1 (* 2 3))");
    EXPECT_EQ(tree("1 - 2 - 3"), "(- (- 1 2) 3)");
    EXPECT_EQ(tree("8 / 4 / 2"), "(/ (/ 8 4) 2)");
    EXPECT_EQ(tree("-a * b"), "(* (- a) b)");
    EXPECT_EQ(tree("(frame-1)/47"), "(/ (- frame 1) 47)");
    EXPECT_EQ(tree("x = 1e-3 + .5 + 2."), "x = (+ (+ 0.001 0.5) 2)");
    EXPECT_EQ(tree("dissolve(S, t) plus dissolve(D, 1 - t)"), "(plus (dissolve S t) (dissolve D (- 1 t)))");
}

TEST(ExprParser, EveryInfixKeywordFromTheTableParsesAndMatchesItsFunction) {
    int infix_rows = 0;
    for (const auto& row : comp::binary_ops()) {
        std::string fn = std::string(row.name);
        EXPECT_EQ(tree(fn + "(A, B)"), "(" + fn + " A B)") << fn;
        if (row.infix.empty()) continue;
        ++infix_rows;
        EXPECT_EQ(tree("A " + std::string(row.infix) + " B"), "(" + fn + " A B)") << row.infix;
    }
    EXPECT_GE(infix_rows, 7);  // over, in, out, atop, xor, plus, under at least
    EXPECT_EQ(tree("A held-out-by B"), "(out A B)");
    EXPECT_EQ(tree("A held_out_by B"), "(out A B)");
    EXPECT_EQ(tree("A under B"), "(dst_over A B)");
    EXPECT_EQ(tree("under(A, B)"), "(dst_over A B)");
}

TEST(ExprParser, KeywordsAreCaseSensitiveSoCapitalizedNamesAreFree) {
    EXPECT_EQ(tree("Over = A; In = B; Over in In"), "(in Over In)");
}

TEST(ExprParser, HyphenatedKeywordNeedsNoSpaces) {
    // Hyphens join only words that make a keyword; otherwise '-' is a minus.
    EXPECT_EQ(tree("x = held-y"), "x = (- held y)");
    EXPECT_EQ(tree("A held-out-by B held_out_by C"), "(out (out A B) C)");
}

TEST(ExprParser, StatementsBySemicolonNewlineAndContinuation) {
    Parsed p = parse("A = X over Y; B = A in Z\n# comment\n\nC = B over\n    A  # continued after an operator\n");
    ASSERT_TRUE(p.diagnostics.empty()) << expr::format(p.diagnostics, p.source);
    ASSERT_EQ(p.ast.statements.size(), 3u);
    EXPECT_EQ(expr::to_string(p.ast, p.ast.statements[2]), "C = (over B A)");
}

TEST(ExprParser, LinesContinueInsideParenthesesAndBeforeALeadingOperator) {
    EXPECT_EQ(tree("Image2 = (FFire plus (BFire out Planet))\n         over darken(Planet, .8)\n         over Stars\n"),
              "Image2 = (over (over (plus FFire (out BFire Planet)) (darken Planet 0.8)) Stars)");
    EXPECT_EQ(tree("P = render(\"s.json\",\n  pass=\"color\"\n)"), "P = (render \"s.json\" pass=\"color\")");
    EXPECT_EQ(tree("X = (A over\n B\n)\nX"), "X");
    EXPECT_EQ(tree("L = [\"a\"\n, \"b\"]"), "L = (list \"a\" \"b\")");
    // A call or an assignment at the start of a line is a new statement.
    Parsed p = parse("A = B\nover(B, C)");
    EXPECT_TRUE(p.diagnostics.empty());
    EXPECT_EQ(p.ast.statements.size(), 2u);
    p = parse("A = B\nover = C");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].code, expr::Code::ReservedName);
    // A blank line ends the statement.
    p = parse("A = B\n\nover C");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].code, expr::Code::ExpectedExpression);
}

TEST(ExprParser, AnUnclosedParenthesisNamesWhereItWasOpened) {
    Parsed p = parse("A = (B over C\nD = E\nF = G");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].code, expr::Code::ExpectedClosing);
    EXPECT_EQ(p.diagnostics[0].line, 2);
    EXPECT_NE(p.diagnostics[0].message.find("'(' at line 1, col 5"), std::string::npos) << p.diagnostics[0].message;
    ASSERT_EQ(p.ast.statements.size(), 2u);  // the next line was taken into it; the one after is fine
    EXPECT_GE(p.ast.statements[1].expr, 0);
}

TEST(ExprParser, CallsWithKeywordArgumentsAndLists) {
    EXPECT_EQ(tree("P = render(\"scenes/planet.json\", pass=\"color\", objects=[\"Planet\", \"Moon\"], samples=4)"),
              "P = (render \"scenes/planet.json\" pass=\"color\" objects=(list \"Planet\" \"Moon\") samples=4)");
    EXPECT_EQ(tree("L = load(\"a \\\"b\\\".png\", colorspace=\"sRGB\")"),
              "L = (load \"a \"b\".png\" colorspace=\"sRGB\")");
}

struct SyntaxCase {
    const char* text;
    const char* code;
    int line, column;
};

TEST(ExprParser, SyntaxErrorsHaveCodesAndPositions) {
    const SyntaxCase cases[] = {
        {"A = B @ C", "E101", 1, 7},
        {"A = load(\"x.exr)", "E102", 1, 10},
        {"A = dissolve(B, 1.2.3)", "E103", 1, 17},
        {"A = dissolve(B, 2x)", "E103", 1, 17},
        {"A = 1e999", "E103", 1, 5},
        {"X = A\nD = (A in C) over )", "E104", 2, 19},
        {"A over", "E104", 1, 7},
        {"D = (A in C", "E105", 1, 12},
        {"D = darken(A, 0.5", "E105", 1, 18},
        {"A ovr B", "E106", 1, 3},
        {"D = darken(A 0.5)", "E107", 1, 14},
        {"A over B = C", "E108", 1, 1},
        {"# nothing here\n", "E109", 1, 1},
        {"over = A", "E204", 1, 1},
    };
    for (const auto& c : cases) {
        Parsed p = parse(c.text);
        ASSERT_FALSE(p.diagnostics.empty()) << c.text;
        const auto& d = p.diagnostics.front();
        EXPECT_EQ(id(d), c.code) << c.text << "\n" << expr::format(d, p.source);
        EXPECT_EQ(d.line, c.line) << c.text;
        EXPECT_EQ(d.column, c.column) << c.text;
        EXPECT_TRUE(d.has_range);
    }
}

TEST(ExprParser, MessageSaysWhatWasExpectedAndShowsACaret) {
    Parsed p = parse("X = A\nD = (A in C) over )");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    std::string text = expr::format(p.diagnostics[0], p.source);
    EXPECT_NE(text.find("test.comp: line 2, col 19: error E104: expected an image after 'over', found ')'"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("2 | D = (A in C) over )\n"), std::string::npos) << text;
    EXPECT_NE(text.find("  | " + std::string(18, ' ') + "^\n"), std::string::npos) << text;
}

TEST(ExprParser, MisspeltOperatorGetsASuggestion) {
    Parsed p = parse("A ovr B");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].note, "did you mean 'over'?");
    p = parse("A atpo B");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].note, "did you mean 'atop'?");
}

TEST(ExprParser, RecoversAtTheNextStatementAndReportsSeveralErrors) {
    Parsed p = parse("A = B ovr C\nC = D @ E\nF = G over H\nI = J over )\n");
    ASSERT_EQ(p.diagnostics.size(), 3u) << expr::format(p.diagnostics, p.source);
    EXPECT_EQ(p.diagnostics[0].line, 1);
    EXPECT_EQ(p.diagnostics[1].line, 2);
    EXPECT_EQ(p.diagnostics[2].line, 4);
    ASSERT_EQ(p.ast.statements.size(), 4u);
    EXPECT_EQ(p.ast.statements[0].expr, -1);  // kept, but marked as not parsed
    EXPECT_EQ(p.ast.statements[0].name, "A");
    EXPECT_GE(p.ast.statements[2].expr, 0);
}

TEST(ExprParser, OneErrorPerStatementAndABoundOnTheTotal) {
    Parsed p = parse("A = ) ) ) @ @ @");
    EXPECT_EQ(p.diagnostics.size(), 1u);
    std::string many;
    for (int i = 0; i < 500; ++i) many += "A = )\n";
    p = parse(many);
    EXPECT_EQ(int(p.diagnostics.size()), expr::max_errors);
}

TEST(ExprParser, DeepNestingAndLongChainsFailCleanlyInsteadOfOverflowingTheStack) {
    Parsed p = parse(std::string(100000, '(') + "A" + std::string(100000, ')'));
    ASSERT_FALSE(p.diagnostics.empty());
    EXPECT_EQ(id(p.diagnostics[0]), "E110");
    std::string chain = "A";
    for (int i = 0; i < 20000; ++i) chain += " over A";
    p = parse(chain);
    ASSERT_FALSE(p.diagnostics.empty());
    EXPECT_EQ(id(p.diagnostics[0]), "E110");
    std::string minus(100000, '-');
    p = parse(minus + "1");
    ASSERT_FALSE(p.diagnostics.empty());
    EXPECT_EQ(id(p.diagnostics[0]), "E110");
    // Within the limit is fine.
    std::string ok = "A";
    for (int i = 0; i < 200; ++i) ok += " over A";
    EXPECT_TRUE(parse(ok).diagnostics.empty());
}

TEST(ExprParser, ColumnsCountCharactersNotBytes) {
    Parsed p = parse("# größe\nA = \"é\" @");
    ASSERT_EQ(p.diagnostics.size(), 1u);
    EXPECT_EQ(p.diagnostics[0].line, 2);
    EXPECT_EQ(p.diagnostics[0].column, 9);
}

TEST(ExprParser, EditDistanceAndSuggestions) {
    EXPECT_EQ(expr::edit_distance("over", "ovre"), 1u);
    EXPECT_EQ(expr::edit_distance("kitten", "sitting"), 3u);
    EXPECT_EQ(expr::closest("Plannet", {"Planet", "Stars"}), "Planet");
    EXPECT_EQ(expr::closest("xyz", {"Planet", "Stars"}), "");
    EXPECT_EQ(expr::closest("planet", {"Planet"}), "Planet");
}

TEST(ExprParser, ManyUndefinedNamesStayBoundedAndFast) {
    // Each undefined name would search all the others for a suggestion: capped, so this is quick.
    std::string text;
    for (int i = 0; i < 20000; ++i) text += "N" + std::to_string(i) + " = Q" + std::to_string(i) + " over R\n";
    expr::CompileOptions o;
    expr::Script s = expr::compile(text, "big.comp", o);
    EXPECT_FALSE(s.ok());
    EXPECT_LE(s.diagnostics.size(), std::size_t(expr::max_errors));
}

TEST(ExprParser, ALongScriptOfSharedNamesCompiles) {
    // B = A over A; C = B over B; ...: linear in the script, not exponential.
    std::string text = "S0 = A over A\n";
    for (int i = 1; i < 5000; ++i)
        text += "S" + std::to_string(i) + " = S" + std::to_string(i - 1) + " over S" + std::to_string(i - 1) + "\n";
    expr::CompileOptions o;
    o.inputs = {"A"};
    expr::Script s = expr::compile(text, "long.comp", o);
    EXPECT_TRUE(s.ok()) << s.format_diagnostics().substr(0, 500);
}

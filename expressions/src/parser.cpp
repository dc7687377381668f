// comp::expr — lexer and table-driven Pratt parser (after clox): each token kind has a
// prefix rule, an infix rule and a precedence. All compositing operators share one
// precedence below arithmetic, and left associativity falls out of parsing the right
// operand one level tighter. The parser is reentrant: all state lives in a Parser value.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "comp/expr/ast.h"

namespace comp::expr {

// ---- keywords, from the operator table ---------------------------------------------------


namespace {

struct Spelling {
    std::string word;
    BinaryOp op;
};

// Every infix spelling, built once from the table: each row's `infix`, and Porter & Duff's
// own wording when the table accepts it ("A held out by B": held_out_by, held-out-by).
// Matching is exact: the language is case-sensitive, so `Over` and `In` stay free as names.
const std::vector<Spelling>& spellings() {
    static const std::vector<Spelling> table = [] {
        std::vector<Spelling> out;
        for (const auto& row : binary_ops()) {
            if (row.infix.empty()) continue;
            out.push_back({std::string(row.infix), row.op});
            std::string_view paper = row.paper;
            if (paper.size() > 4 && paper.substr(0, 2) == "A " && paper.substr(paper.size() - 2) == " B") {
                std::string words(paper.substr(2, paper.size() - 4));
                if (words == row.infix) continue;
                std::string snake = words, kebab = words;
                std::replace(snake.begin(), snake.end(), ' ', '_');
                std::replace(kebab.begin(), kebab.end(), ' ', '-');
                if (find_binary_op(snake) == row.op) {
                    out.push_back({snake, row.op});
                    out.push_back({kebab, row.op});
                }
            }
        }
        return out;
    }();
    return table;
}

}  // namespace

std::optional<BinaryOp> infix_keyword(std::string_view word) {
    for (const auto& s : spellings())
        if (s.word == word) return s.op;
    return std::nullopt;
}

std::vector<std::string> infix_keywords() {
    std::vector<std::string> out;
    for (const auto& s : spellings()) out.push_back(s.word);
    return out;
}

std::optional<BinaryOp> binary_function(std::string_view name) {
    for (const auto& row : binary_ops())
        if (row.name == name) return row.op;
    return infix_keyword(name);
}

namespace {

// ---- lexer --------------------------------------------------------------------------------

enum class Tok {
    Name, Keyword, Number, String, LParen, RParen, LBracket, RBracket, Comma, Equals,
    Semicolon, Newline, Plus, Minus, Star, Slash, End, Error
};

struct Token {
    Tok kind = Tok::End;
    SourceRange range;
    double number = 0;
    BinaryOp op = BinaryOp::Over;
    std::string text;      // Name/Keyword: the word; String: the contents
    Code error = Code::UnexpectedCharacter;  // Tok::Error
    std::string message;                      // Tok::Error
};

bool name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

class Lexer {
  public:
    explicit Lexer(std::string_view text) : s_(text) {}

    Token next() {
        skip_blanks();
        Token t;
        t.range = {i_, i_};
        if (i_ >= s_.size()) return t;
        char c = s_[i_];
        if (c == '\n') return single(Tok::Newline);
        if (name_start(c)) return word();
        if (std::isdigit(static_cast<unsigned char>(c)) ||
            (c == '.' && i_ + 1 < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_ + 1]))))
            return number();
        if (c == '"') return string();
        switch (c) {
            case '(': return single(Tok::LParen);
            case ')': return single(Tok::RParen);
            case '[': return single(Tok::LBracket);
            case ']': return single(Tok::RBracket);
            case ',': return single(Tok::Comma);
            case '=': return single(Tok::Equals);
            case ';': return single(Tok::Semicolon);
            case '+': return single(Tok::Plus);
            case '-': return single(Tok::Minus);
            case '*': return single(Tok::Star);
            case '/': return single(Tok::Slash);
            default: break;
        }
        // One whole UTF-8 sequence, so the caret sits under one character.
        std::size_t n = 1;
        while (i_ + n < s_.size() && (static_cast<unsigned char>(s_[i_ + n]) & 0xC0) == 0x80 && n < 4) ++n;
        std::string shown(s_.substr(i_, n));
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
            static const char* hex = "0123456789abcdef";
            shown = std::string("\\x") + hex[(c >> 4) & 15] + hex[c & 15];
        }
        t = error(Code::UnexpectedCharacter, "unexpected character '" + shown + "'", n);
        return t;
    }

  private:
    void skip_blanks() {
        while (i_ < s_.size()) {
            char c = s_[i_];
            if (c == ' ' || c == '\t' || c == '\r') {
                ++i_;
            } else if (c == '#') {
                while (i_ < s_.size() && s_[i_] != '\n') ++i_;
            } else {
                break;
            }
        }
    }

    Token single(Tok kind) {
        Token t;
        t.kind = kind;
        t.range = {i_, i_ + 1};
        ++i_;
        return t;
    }

    Token error(Code code, std::string message, std::size_t length) {
        Token t;
        t.kind = Tok::Error;
        t.range = {i_, i_ + length};
        t.error = code;
        t.message = std::move(message);
        i_ += length;
        return t;
    }

    std::size_t name_end(std::size_t from) const {
        while (from < s_.size() && name_char(s_[from])) ++from;
        return from;
    }

    Token word() {
        std::size_t begin = i_, end = name_end(i_);
        // A hyphenated keyword (held-out-by) is one token when written without spaces.
        // Try the longest run of up to four hyphen-joined words first.
        std::vector<std::size_t> ends{end};
        while (ends.size() < 4 && ends.back() + 1 < s_.size() && s_[ends.back()] == '-' &&
               name_start(s_[ends.back() + 1]))
            ends.push_back(name_end(ends.back() + 1));
        for (std::size_t k = ends.size(); k-- > 1;) {
            std::string_view w = s_.substr(begin, ends[k] - begin);
            if (auto op = infix_keyword(w)) return keyword(begin, ends[k], *op);
        }
        std::string_view w = s_.substr(begin, end - begin);
        if (auto op = infix_keyword(w)) return keyword(begin, end, *op);
        Token t;
        t.kind = Tok::Name;
        t.range = {begin, end};
        t.text = std::string(w);
        i_ = end;
        return t;
    }

    Token keyword(std::size_t begin, std::size_t end, BinaryOp op) {
        Token t;
        t.kind = Tok::Keyword;
        t.range = {begin, end};
        t.op = op;
        t.text = std::string(s_.substr(begin, end - begin));
        i_ = end;
        return t;
    }

    Token number() {
        std::size_t begin = i_, j = i_;
        auto digits = [&] { while (j < s_.size() && std::isdigit(static_cast<unsigned char>(s_[j]))) ++j; };
        digits();
        if (j < s_.size() && s_[j] == '.') { ++j; digits(); }
        bool bad = false;
        if (j < s_.size() && (s_[j] == 'e' || s_[j] == 'E')) {
            ++j;
            if (j < s_.size() && (s_[j] == '+' || s_[j] == '-')) ++j;
            std::size_t exponent = j;
            digits();
            bad = j == exponent;
        }
        // "1.2.3", "2x", "1e": the whole run is one bad literal, not several tokens.
        std::size_t end = j;
        while (end < s_.size() && (name_char(s_[end]) || s_[end] == '.')) ++end;
        if (bad || end != j) {
            i_ = begin;
            return error(Code::BadNumber, "malformed number '" + std::string(s_.substr(begin, end - begin)) + "'",
                         end - begin);
        }
        Token t;
        t.kind = Tok::Number;
        t.range = {begin, j};
        auto [ptr, ec] = std::from_chars(s_.data() + begin, s_.data() + j, t.number);
        if (ec != std::errc() || !std::isfinite(t.number)) {
            i_ = begin;
            return error(Code::BadNumber, "number '" + std::string(s_.substr(begin, j - begin)) + "' is too large",
                         j - begin);
        }
        i_ = j;
        return t;
    }

    Token string() {
        std::size_t begin = i_, j = i_ + 1;
        std::string value;
        while (j < s_.size() && s_[j] != '"' && s_[j] != '\n') {
            if (s_[j] == '\\' && j + 1 < s_.size() && s_[j + 1] != '\n') {
                char e = s_[j + 1];
                value += e == 'n' ? '\n' : e == 't' ? '\t' : e;
                j += 2;
            } else {
                value += s_[j++];
            }
        }
        if (j >= s_.size() || s_[j] != '"') {
            i_ = begin;
            return error(Code::UnterminatedString, "string is not closed: expected '\"' before the end of the line",
                         j - begin);
        }
        Token t;
        t.kind = Tok::String;
        t.range = {begin, j + 1};
        t.text = std::move(value);
        i_ = j + 1;
        return t;
    }

    std::string_view s_;
    std::size_t i_ = 0;
};

// ---- parser -------------------------------------------------------------------------------

enum Prec { PrecNone, PrecComposite, PrecTerm, PrecFactor, PrecUnary };

class Parser;
using PrefixFn = ExprId (Parser::*)();
using InfixFn = ExprId (Parser::*)(ExprId);
struct Rule {
    PrefixFn prefix;
    InfixFn infix;
    Prec precedence;
};

class Parser {
  public:
    Parser(const Source& source, std::vector<Diagnostic>& diagnostics)
        : source_(source), lexer_(source.text()), diagnostics_(diagnostics) {}

    Ast run() {
        advance();
        while (current_.kind != Tok::End && !stopped()) {
            if (current_.kind == Tok::Newline || current_.kind == Tok::Semicolon) {
                advance();
                continue;
            }
            statement();
        }
        if (ast_.statements.empty() && !stopped() && errors_ == 0)
            report(Code::EmptyScript, {0, 0}, "the script has no statement: expected e.g. 'A over B'");
        return std::move(ast_);
    }

  private:
    static const Rule& rule(Tok kind);

    bool stopped() const { return errors_ >= max_errors; }

    void report(Code code, SourceRange range, std::string message, std::string note = {}) {
        failed_ = true;
        if (panic_ || stopped()) return;
        panic_ = true;
        ++errors_;
        diagnostics_.push_back(make_diagnostic(source_, code, range, std::move(message), std::move(note)));
    }

    // A newline does not end a statement right after a token that needs more on its right
    // (an operator, '(', '[', ',', '='), inside parentheses or brackets, or when the next line
    // starts with an infix operator: long expressions can be broken before or after one.
    static bool continues(Tok kind) {
        switch (kind) {
            case Tok::Keyword: case Tok::Plus: case Tok::Minus: case Tok::Star: case Tok::Slash:
            case Tok::LParen: case Tok::LBracket: case Tok::Comma: case Tok::Equals:
                return true;
            default:
                return false;
        }
    }

    void advance() {
        before_end_ = previous_.range.end;
        previous_ = std::move(current_);
        for (;;) {
            current_ = lexer_.next();
            if (current_.kind == Tok::Error) {
                report(current_.error, current_.range, current_.message);
                continue;
            }
            if (current_.kind == Tok::Newline && !syncing_ &&
                (continues(previous_.kind) || nesting_ > 0 || next_line_continues()))
                continue;
            break;
        }
    }

    // The line after a newline starts with an infix operator (`over B`, but not a call
    // `over(A, B)` nor the mistake `over = ...`): it continues the statement. Looks at most
    // two tokens ahead, so runs of newlines cost nothing extra.
    bool next_line_continues() const {
        Lexer copy = lexer_;
        Token t = copy.next();
        if (t.kind != Tok::Keyword) return false;
        Token u = copy.next();
        return u.kind != Tok::LParen && u.kind != Tok::Equals;
    }

    Token peek() const {
        Lexer copy = lexer_;
        Token t = copy.next();
        while (t.kind == Tok::Error) t = copy.next();
        return t;
    }

    std::string describe(const Token& t) const {
        switch (t.kind) {
            case Tok::Name: return "name '" + t.text + "'";
            case Tok::Keyword: return "operator '" + t.text + "'";
            case Tok::Number: return "number " + std::string(source_.slice(t.range));
            case Tok::String: return "string " + std::string(source_.slice(t.range));
            case Tok::Newline: return "end of line";
            case Tok::End: return "end of script";
            default: {
                std::string quoted(1, '\'');
                quoted.append(source_.slice(t.range));
                return quoted + "'";
            }
        }
    }

    // Where to point for "found X": at X, except that a missing thing at the end of a line
    // is shown right after what came before it, not at the start of the next line.
    static SourceRange where(const Token& found, std::size_t end_of_before) {
        if (found.kind == Tok::End || found.kind == Tok::Newline) return {end_of_before, end_of_before};
        return found.range;
    }

    bool at_statement_end() const {
        return current_.kind == Tok::Newline || current_.kind == Tok::Semicolon || current_.kind == Tok::End;
    }

    void statement() {
        Statement s;
        s.range.begin = current_.range.begin;
        failed_ = false;
        if ((current_.kind == Tok::Name || current_.kind == Tok::Keyword) && peek().kind == Tok::Equals) {
            if (current_.kind == Tok::Keyword)
                report(Code::ReservedName, current_.range,
                       "'" + current_.text + "' is an operator and cannot be used as a name");
            s.name = current_.text;
            s.name_range = current_.range;
            advance();  // name
            advance();  // '='
            s.expr = expression("an expression after '='");
        } else {
            s.expr = expression("an expression");
            if (current_.kind == Tok::Equals && s.expr >= 0)
                report(Code::AssignToNonName, ast_.at(s.expr).range,
                       "the left of '=' must be a single name, found an expression");
        }
        if (!at_statement_end()) {
            std::string note;
            if (current_.kind == Tok::Name) {
                std::string guess = closest(current_.text, infix_keywords());
                if (!guess.empty()) note = "did you mean '" + guess + "'?";
            }
            report(Code::ExpectedEndOfStatement, current_.range,
                   "expected an operator or the end of the statement, found " + describe(current_),
                   std::move(note));
        }
        // Resynchronize: skip to the end of the statement, newlines now ending it.
        syncing_ = true;
        while (!at_statement_end()) advance();
        syncing_ = false;
        panic_ = false;
        nesting_ = 0;  // an error may have left parentheses open
        s.range.end = previous_.range.end;
        if (failed_) s.expr = -1;
        ast_.statements.push_back(std::move(s));
    }

    ExprId expression(const std::string& expected) { return precedence(PrecComposite, expected); }

    ExprId precedence(Prec prec, const std::string& expected) {
        if (depth_ >= max_expression_depth) {
            report(Code::TooDeep, current_.range,
                   "expression nested more than " + std::to_string(max_expression_depth) + " levels deep");
            return -1;
        }
        ++depth_;
        advance();
        PrefixFn prefix = rule(previous_.kind).prefix;
        ExprId left = -1;
        if (!prefix) {
            std::string note;
            if (previous_.kind == Tok::Keyword)
                note = "'" + previous_.text + "' is an infix operator: write 'A " + previous_.text + " B'";
            report(Code::ExpectedExpression, where(previous_, before_end_),
                   "expected " + expected + ", found " + describe(previous_), note);
        } else {
            left = (this->*prefix)();
            while (left >= 0 && prec <= rule(current_.kind).precedence) {
                advance();
                left = (this->*rule(previous_.kind).infix)(left);
            }
        }
        --depth_;
        return left;
    }

    ExprId add(Expr e) {
        // Operand chains (A over B over C ...) build depth without recursion in the parser;
        // bound the tree's depth too, since the later phases walk it recursively.
        int d = 1;
        for (ExprId c : e.children)
            if (c >= 0) d = std::max(d, depths_[std::size_t(c)] + 1);
        if (d > max_expression_depth) {
            report(Code::TooDeep, e.op_range,
                   "expression nested or chained more than " + std::to_string(max_expression_depth) +
                       " operators deep; split it into named statements");
            return -1;
        }
        depths_.push_back(d);
        ast_.nodes.push_back(std::move(e));
        return ExprId(ast_.nodes.size() - 1);
    }

    // -- prefix rules --
    // A leaf from the token just consumed: a number keeps its value, a string or name its text.
    ExprId leaf(ExprKind kind) {
        Expr e;
        e.kind = kind;
        e.range = e.op_range = previous_.range;
        if (kind == ExprKind::Number)
            e.number = previous_.number;
        else
            e.text = previous_.text;
        return add(std::move(e));
    }

    ExprId number() { return leaf(ExprKind::Number); }
    ExprId string() { return leaf(ExprKind::String); }

    ExprId name() {
        if (current_.kind == Tok::LParen) return call();
        return leaf(ExprKind::Name);
    }

    ExprId keyword() {
        if (current_.kind == Tok::LParen) return call();
        report(Code::ExpectedExpression, previous_.range,
               "expected an image, found operator '" + previous_.text + "'",
               "'" + previous_.text + "' is an infix operator: write 'A " + previous_.text + " B', or call it as " +
                   previous_.text + "(A, B)");
        return -1;
    }

    ExprId call() {
        Expr e;
        e.kind = ExprKind::Call;
        e.text = previous_.text;
        e.op_range = previous_.range;
        e.range.begin = previous_.range.begin;
        ++nesting_;
        advance();  // '('
        while (current_.kind != Tok::RParen) {
            ExprId arg;
            if (current_.kind == Tok::Name && peek().kind == Tok::Equals) {
                Expr k;
                k.kind = ExprKind::Keyword;
                k.text = current_.text;
                k.op_range = current_.range;
                k.range.begin = current_.range.begin;
                advance();
                advance();
                ExprId value = expression("a value after '" + k.text + "='");
                if (value < 0) return -1;
                k.range.end = ast_.at(value).range.end;
                k.children.push_back(value);
                arg = add(std::move(k));
            } else {
                arg = expression("an argument to " + e.text + "()");
            }
            if (arg < 0) return -1;
            e.children.push_back(arg);
            if (current_.kind == Tok::Comma) {
                advance();
                continue;
            }
            if (current_.kind != Tok::RParen) {
                if (at_statement_end())
                    report(Code::ExpectedClosing, where(current_, previous_.range.end),
                           "expected ')' to close the call of " + e.text + "(), found " + describe(current_));
                else
                    report(Code::ExpectedSeparator, current_.range,
                           "expected ',' or ')' after an argument of " + e.text + "(), found " + describe(current_));
                return -1;
            }
        }
        e.range.end = current_.range.end;
        --nesting_;
        advance();  // ')'
        return add(std::move(e));
    }

    ExprId grouping() {
        Token open = previous_;
        ++nesting_;
        ExprId inner = expression("an expression after '('");
        if (inner < 0) return -1;
        if (current_.kind != Tok::RParen) {
            auto [line, col] = source_.line_column(open.range.begin);
            report(Code::ExpectedClosing, where(current_, previous_.range.end),
                   "expected ')' to close the '(' at line " + std::to_string(line) + ", col " + std::to_string(col) +
                       ", found " + describe(current_));
            return -1;
        }
        --nesting_;
        advance();
        ast_.nodes[std::size_t(inner)].range = {open.range.begin, previous_.range.end};
        return inner;
    }

    ExprId list() {
        Expr e;
        e.kind = ExprKind::List;
        e.range.begin = e.op_range.begin = previous_.range.begin;
        e.op_range.end = previous_.range.end;
        ++nesting_;
        while (current_.kind != Tok::RBracket) {
            ExprId item = expression("a list item");
            if (item < 0) return -1;
            e.children.push_back(item);
            if (current_.kind == Tok::Comma) {
                advance();
                continue;
            }
            if (current_.kind != Tok::RBracket) {
                report(at_statement_end() ? Code::ExpectedClosing : Code::ExpectedSeparator,
                       where(current_, previous_.range.end),
                       "expected ',' or ']' in a list, found " + describe(current_));
                return -1;
            }
        }
        e.range.end = current_.range.end;
        --nesting_;
        advance();
        return add(std::move(e));
    }

    ExprId negate() {
        Token op = previous_;
        ExprId operand = precedence(PrecUnary, "a number after '-'");
        if (operand < 0) return -1;
        Expr e;
        e.kind = ExprKind::Negate;
        e.op_range = op.range;
        e.range = {op.range.begin, ast_.at(operand).range.end};
        e.children.push_back(operand);
        return add(std::move(e));
    }

    // -- infix rules --
    ExprId composite(ExprId left) {
        Token op = previous_;
        // One level tighter on the right: that is what makes the operators left-associative.
        ExprId right = precedence(PrecTerm, "an image after '" + op.text + "'");
        if (right < 0) return -1;
        Expr e;
        e.kind = ExprKind::Binary;
        e.op = op.op;
        e.op_range = op.range;
        e.range = {ast_.at(left).range.begin, ast_.at(right).range.end};
        e.children = {left, right};
        return add(std::move(e));
    }

    ExprId arith(ExprId left) {
        Token op = previous_;
        char c = source_.text()[op.range.begin];
        Prec p = rule(op.kind).precedence;
        ExprId right = precedence(Prec(p + 1), std::string("a number after '") + c + "'");
        if (right < 0) return -1;
        Expr e;
        e.kind = ExprKind::Arith;
        e.arith = c;
        e.op_range = op.range;
        e.range = {ast_.at(left).range.begin, ast_.at(right).range.end};
        e.children = {left, right};
        return add(std::move(e));
    }

    const Source& source_;
    Lexer lexer_;
    std::vector<Diagnostic>& diagnostics_;
    Ast ast_;
    std::vector<int> depths_;
    Token previous_, current_;
    std::size_t before_end_ = 0;  // where the token before previous_ ended
    bool panic_ = false, failed_ = false, syncing_ = false;
    int errors_ = 0, depth_ = 0;
    int nesting_ = 0;  // open '(' and '[': newlines inside them do not end the statement
};

const Rule& Parser::rule(Tok kind) {
    // The Pratt table, indexed by token kind.
    static const Rule rules[] = {
        /* Name      */ {&Parser::name, nullptr, PrecNone},
        /* Keyword   */ {&Parser::keyword, &Parser::composite, PrecComposite},
        /* Number    */ {&Parser::number, nullptr, PrecNone},
        /* String    */ {&Parser::string, nullptr, PrecNone},
        /* LParen    */ {&Parser::grouping, nullptr, PrecNone},
        /* RParen    */ {nullptr, nullptr, PrecNone},
        /* LBracket  */ {&Parser::list, nullptr, PrecNone},
        /* RBracket  */ {nullptr, nullptr, PrecNone},
        /* Comma     */ {nullptr, nullptr, PrecNone},
        /* Equals    */ {nullptr, nullptr, PrecNone},
        /* Semicolon */ {nullptr, nullptr, PrecNone},
        /* Newline   */ {nullptr, nullptr, PrecNone},
        /* Plus      */ {nullptr, &Parser::arith, PrecTerm},
        /* Minus     */ {&Parser::negate, &Parser::arith, PrecTerm},
        /* Star      */ {nullptr, &Parser::arith, PrecFactor},
        /* Slash     */ {nullptr, &Parser::arith, PrecFactor},
        /* End       */ {nullptr, nullptr, PrecNone},
        /* Error     */ {nullptr, nullptr, PrecNone},
    };
    static_assert(sizeof(rules) / sizeof(rules[0]) == std::size_t(Tok::Error) + 1);
    return rules[std::size_t(kind)];
}

// ---- printing -----------------------------------------------------------------------------

std::string number_text(double v) {
    char buf[64];
    auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, ptr);
}

}  // namespace

Ast parse(const Source& source, std::vector<Diagnostic>& diagnostics) {
    return Parser(source, diagnostics).run();
}

std::string to_string(const Ast& ast, ExprId id) {
    if (id < 0) return "<error>";
    const Expr& e = ast.at(id);
    auto children = [&](std::string head) {
        std::string out(1, '(');
        out += head;
        for (ExprId c : e.children) {
            out += ' ';
            out += to_string(ast, c);
        }
        return out + ")";
    };
    switch (e.kind) {
        case ExprKind::Number: return number_text(e.number);
        case ExprKind::String: return "\"" + e.text + "\"";
        case ExprKind::Name: return e.text;
        case ExprKind::List: return children("list");
        case ExprKind::Negate: return children("-");
        case ExprKind::Arith: return children(std::string(1, e.arith));
        case ExprKind::Binary: return children(std::string(info(e.op).name));
        case ExprKind::Call: {
            std::optional<BinaryOp> op = binary_function(e.text);
            return children(op ? std::string(info(*op).name) : e.text);
        }
        case ExprKind::Keyword: return e.text + "=" + to_string(ast, e.children.at(0));
    }
    return "?";
}

std::string to_string(const Ast& ast, const Statement& s) {
    return (s.name.empty() ? std::string() : s.name + " = ") + to_string(ast, s.expr);
}

}  // namespace comp::expr

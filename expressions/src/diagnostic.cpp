// comp::expr — the diagnostic code table, source positions and the caret rendering.
#include "comp/expr/diagnostic.h"

#include <algorithm>
#include <stdexcept>

#include "comp/suggest.h"

namespace comp::expr {

const std::vector<CodeInfo>& codes() {
    using S = Severity;
    static const std::vector<CodeInfo> table = {
        {Code::UnexpectedCharacter, "E101", S::Error, "a character that starts no token"},
        {Code::UnterminatedString, "E102", S::Error, "a string without its closing quote"},
        {Code::BadNumber, "E103", S::Error, "a malformed or unrepresentable number literal"},
        {Code::ExpectedExpression, "E104", S::Error, "an operand is missing"},
        {Code::ExpectedClosing, "E105", S::Error, "a '(' or '[' is not closed"},
        {Code::ExpectedEndOfStatement, "E106", S::Error,
         "something follows a complete expression (often a misspelt operator)"},
        {Code::ExpectedSeparator, "E107", S::Error, "arguments not separated by ','"},
        {Code::AssignToNonName, "E108", S::Error, "the left of '=' is not a name"},
        {Code::EmptyScript, "E109", S::Error, "the script has no statement"},
        {Code::TooDeep, "E110", S::Error, "an expression nested or chained too deeply"},
        {Code::UndefinedName, "E201", S::Error, "a name that is not defined (yet)"},
        {Code::UnknownFunction, "E202", S::Error, "a call to a function that does not exist"},
        {Code::Redefinition, "E203", S::Error, "a name defined twice"},
        {Code::ReservedName, "E204", S::Error, "an operator or function name used as a variable"},
        {Code::ArgumentCount, "E205", S::Error, "a call with the wrong number of arguments"},
        {Code::TypeMismatch, "E206", S::Error,
         "an image where a number is needed, or the reverse (or a misplaced string or list; deep and flat images "
         "mixed)"},
        {Code::UnknownKeyword, "E207", S::Error, "a keyword argument the function does not take"},
        {Code::DuplicateKeyword, "E208", S::Error, "a keyword argument given twice"},
        {Code::OutOfRange, "E209", S::Error, "a parameter outside its range, or not finite"},
        {Code::FrameWithoutSequence, "E210", S::Error, "`frame` used without --frames"},
        {Code::DivisionByZero, "E211", S::Error, "a constant division by zero"},
        {Code::BadArgumentValue, "E212", S::Error,
         "a keyword argument with an unacceptable value (unknown pass, bad sample count)"},
        {Code::PositionalAfterKeyword, "E213", S::Error,
         "a positional argument after a keyword argument"},
        {Code::ResultNotImage, "E214", S::Error,
         "the script's result (or a saved value) is not an image"},
        {Code::UnknownCommandLineName, "E215", S::Error,
         "--save or --colorspace names something the script does not have"},
        {Code::BadBindingName, "E216", S::Error, "a NAME=FILE binding whose NAME is not a usable name"},
        {Code::UnusedInput, "W301", S::Warning, "an input bound on the command line is never used"},
        {Code::UnusedStatement, "W302", S::Warning,
         "a statement whose value does not reach the result"},
    };
    return table;
}

const CodeInfo& info(Code code) {
    for (const auto& c : codes())
        if (c.code == code) return c;
    throw std::logic_error("comp::expr: diagnostic code missing from the table");
}

Source::Source(std::string text, std::string name) : text_(std::move(text)), name_(std::move(name)) {
    line_starts_.push_back(0);
    for (std::size_t i = 0; i < text_.size(); ++i)
        if (text_[i] == '\n') line_starts_.push_back(i + 1);
}

std::pair<int, int> Source::line_column(std::size_t offset) const {
    offset = std::min(offset, text_.size());
    auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), offset);
    std::size_t line = std::size_t(it - line_starts_.begin());  // 1-based
    std::size_t start = line_starts_[line - 1];
    // Columns count characters: UTF-8 continuation bytes (10xxxxxx) do not start one.
    int column = 1;
    for (std::size_t i = start; i < offset; ++i)
        if ((static_cast<unsigned char>(text_[i]) & 0xC0) != 0x80) ++column;
    return {int(line), column};
}

std::string_view Source::line_text(int line) const {
    if (line < 1 || std::size_t(line) > line_starts_.size()) return {};
    std::size_t start = line_starts_[std::size_t(line - 1)];
    std::size_t end = std::size_t(line) < line_starts_.size() ? line_starts_[std::size_t(line)] - 1
                                                              : text_.size();
    std::string_view v(text_.data() + start, end - start);
    if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
    return v;
}

std::string_view Source::slice(SourceRange r) const {
    r.begin = std::min(r.begin, text_.size());
    r.end = std::clamp(r.end, r.begin, text_.size());
    return std::string_view(text_).substr(r.begin, r.end - r.begin);
}

Diagnostic make_diagnostic(const Source& source, Code code, SourceRange range, std::string message,
                           std::string note) {
    Diagnostic d{code, info(code).severity, std::move(message), std::move(note), true, range, 0, 0};
    auto [line, column] = source.line_column(range.begin);
    d.line = line;
    d.column = column;
    return d;
}

Diagnostic make_command_line_diagnostic(Code code, std::string message, std::string note) {
    return Diagnostic{code, info(code).severity, std::move(message), std::move(note), false, {}, 0, 0};
}

namespace {

// A line of the script made safe to show: tabs become spaces so the caret lines up, and
// control characters (a fuzzer's or a binary file's) become '?'.
std::string printable(std::string_view line) {
    std::string out;
    out.reserve(line.size());
    for (std::size_t i = 0; i < line.size();) {
        unsigned char c = static_cast<unsigned char>(line[i]);
        if (c < 0x80) {
            out += c == '\t' ? ' ' : (c < 0x20 || c == 0x7f) ? '?' : char(c);
            ++i;
            continue;
        }
        // Keep well-formed UTF-8 sequences; a stray byte becomes one '?'.
        std::size_t n = c >= 0xF0 && c < 0xF5 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 && c < 0xE0 ? 2 : 0;
        bool ok = n > 0 && i + n <= line.size();
        for (std::size_t k = 1; ok && k < n; ++k) ok = (static_cast<unsigned char>(line[i + k]) & 0xC0) == 0x80;
        if (ok) {
            out.append(line.substr(i, n));
            i += n;
        } else {
            out += '?';
            ++i;
            while (i < line.size() && (static_cast<unsigned char>(line[i]) & 0xC0) == 0x80) ++i;
        }
    }
    return out;
}

std::size_t characters(std::string_view s) {
    std::size_t n = 0;
    for (char ch : s)
        if ((static_cast<unsigned char>(ch) & 0xC0) != 0x80) ++n;
    return n;
}

}  // namespace

std::string format(const Diagnostic& d, const Source& source) {
    const CodeInfo& ci = info(d.code);
    std::string kind = d.severity == Severity::Error ? "error" : "warning";
    std::string out;
    if (d.has_range) {
        out += source.name() + ": line " + std::to_string(d.line) + ", col " +
               std::to_string(d.column) + ": " + kind + " " + std::string(ci.id) + ": " + d.message +
               "\n";
        std::string_view line = source.line_text(d.line);
        std::string number = std::to_string(d.line);
        out += "  " + number + " | " + printable(line) + "\n";
        out += "  " + std::string(number.size(), ' ') + " | " + std::string(std::size_t(d.column - 1), ' ');
        // Underline the range as far as it stays on this line; at least one caret.
        std::size_t line_begin = std::size_t(line.data() - source.text().data());
        std::size_t line_end = line_begin + line.size();
        std::size_t end = std::min(d.range.end, line_end);
        std::size_t width = end > d.range.begin
                                ? characters(source.slice({d.range.begin, end}))
                                : 1;
        out += '^';
        out.append(width > 1 ? width - 1 : 0, '~');
        out += '\n';
    } else {
        out += "command line: " + kind + " " + std::string(ci.id) + ": " + d.message + "\n";
    }
    if (!d.note.empty()) out += "  note: " + d.note + "\n";
    return out;
}

std::string format(const std::vector<Diagnostic>& ds, const Source& source) {
    std::string out;
    for (const auto& d : ds) out += format(d, source);
    return out;
}

bool has_errors(const std::vector<Diagnostic>& ds) {
    return std::any_of(ds.begin(), ds.end(), [](const Diagnostic& d) { return d.severity == Severity::Error; });
}

// The language suggests with the library's one rule (comp/suggest.h).
std::size_t edit_distance(std::string_view a, std::string_view b) { return comp::edit_distance(a, b); }

std::string closest(std::string_view word, const std::vector<std::string>& candidates) {
    return comp::closest_match(word, candidates);
}

}  // namespace comp::expr

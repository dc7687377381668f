// comp::expr — diagnostics: what went wrong in a script, where, and what was expected.
//
// Every diagnostic carries a stable code (tests and tools match on codes, not wording) and
// a source range (byte offsets), from which line and column are derived. format() renders
// one for a person: the file, line and column, the line itself and a caret under the
// problem. A diagnostic about the command line (a binding, a --save) has no range.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace comp::expr {

// Half-open byte range [begin, end) into the script text.
struct SourceRange {
    std::size_t begin = 0, end = 0;
};

// The stable codes. E1xx: syntax; E2xx: meaning (names, types, ranges); W3xx: warnings.
// The table in diagnostic.cpp (codes()) gives each its id and a one-line summary.
enum class Code {
    UnexpectedCharacter,     // E101
    UnterminatedString,      // E102
    BadNumber,               // E103
    ExpectedExpression,      // E104
    ExpectedClosing,         // E105
    ExpectedEndOfStatement,  // E106
    ExpectedSeparator,       // E107
    AssignToNonName,         // E108
    EmptyScript,             // E109
    TooDeep,                 // E110
    UndefinedName,           // E201
    UnknownFunction,         // E202
    Redefinition,            // E203
    ReservedName,            // E204
    ArgumentCount,           // E205
    TypeMismatch,            // E206
    UnknownKeyword,          // E207
    DuplicateKeyword,        // E208
    OutOfRange,              // E209
    FrameWithoutSequence,    // E210
    DivisionByZero,          // E211
    BadArgumentValue,        // E212
    PositionalAfterKeyword,  // E213
    ResultNotImage,          // E214
    UnknownCommandLineName,  // E215
    BadBindingName,          // E216
    UnusedInput,             // W301
    UnusedStatement,         // W302
};

enum class Severity { Error, Warning };

struct CodeInfo {
    Code code;
    std::string_view id;       // "E104"
    Severity severity;
    std::string_view summary;  // one line, for the docs
};
const std::vector<CodeInfo>& codes();
const CodeInfo& info(Code code);

struct Diagnostic {
    Code code;
    Severity severity = Severity::Error;
    std::string message;        // "expected an image after 'over', found ')'"
    std::string note;           // optional second line: "did you mean 'over'?"
    bool has_range = false;     // false: about the command line, not the script text
    SourceRange range;
    int line = 0, column = 0;   // 1-based; column counts characters, not bytes
};

// The script text with its name ("shot.comp", or "-e") and a line table.
class Source {
  public:
    Source() = default;
    Source(std::string text, std::string name);

    const std::string& text() const { return text_; }
    const std::string& name() const { return name_; }
    // 1-based line and column (in characters) of a byte offset.
    std::pair<int, int> line_column(std::size_t offset) const;
    // Line `line` (1-based) without its newline.
    std::string_view line_text(int line) const;
    std::string_view slice(SourceRange r) const;

  private:
    std::string text_;
    std::string name_;
    std::vector<std::size_t> line_starts_;
};

// Makes a diagnostic at `range` (line and column filled in from source).
Diagnostic make_diagnostic(const Source& source, Code code, SourceRange range, std::string message,
                           std::string note = {});
// A diagnostic about the command line (no range).
Diagnostic make_command_line_diagnostic(Code code, std::string message, std::string note = {});

// "shot.comp: line 2, col 17: error E104: expected ...", the line, a caret line, the note.
std::string format(const Diagnostic& d, const Source& source);
std::string format(const std::vector<Diagnostic>& ds, const Source& source);
bool has_errors(const std::vector<Diagnostic>& ds);

// "did you mean 'X'?" support: comp::closest_match and comp::edit_distance (comp/suggest.h),
// the rule the scene files and renders use too.
std::string closest(std::string_view word, const std::vector<std::string>& candidates);
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace comp::expr

// comp::expr — the language reference generated from the operator table, for `comp --help`,
// `comp --list-operators [--markdown]` and docs/language.md (a test keeps the doc in step).
#pragma once

#include <string>

namespace comp::expr {

// A few lines on the language with an example, for --help.
std::string language_summary();
// Every binary and unary operator with its formula and extent rule: plain text, or the
// Markdown tables that docs/language.md contains verbatim.
std::string operator_reference(bool markdown);
// translate, crop and reformat, and the frame rule, in a few lines (the end of the plain-text
// operator_reference).
std::string placement_reference();
// zover, flatten, deepen, tidy and the deep forms of over and out (part of operator_reference(false)).
std::string depth_reference();

}  // namespace comp::expr

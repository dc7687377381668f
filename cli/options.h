// comp — what the command says about itself: its version, its help footer, a suggestion for
// a misspelt option, and its help again as a man page and as bash completion. All come from
// the one CLI::App that parses the arguments, so none can disagree with --help.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace comp::cli {

// "comp 0.1.0" (comp::version(): the library this command runs against).
std::string version_text();

// The language summary, the operator reference, the exit statuses and where the docs are.
std::string help_footer();

// One line per argument of `extras` that looks like an option, naming it and the option it
// probably is ("comp: unknown option '--outptu' (did you mean '--output'?)"); "" when none
// of `extras` starts with '-'. The suggestion follows comp's one did-you-mean rule
// (comp/suggest.h) over the options `app` has.
std::string unknown_options(const CLI::App& app, const std::vector<std::string>& extras);

// app.help() as a man page (roff, section 1): the same text, escaped for roff.
std::string man_page(const CLI::App& app);

// A bash completion script for `app`'s options (files are completed by bash itself).
std::string bash_completion(const CLI::App& app);

}  // namespace comp::cli

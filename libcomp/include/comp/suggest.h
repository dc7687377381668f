// comp — "did you mean" for every name a person types: a script's names, functions and
// keywords, a scene file's keys and values, the objects and lights a render asks for. One
// rule everywhere, so a typo gets the same suggestion wherever it sits.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace comp {

// Optimal string alignment distance: insert, delete, substitute and swap of neighbours all
// cost 1 (a Levenshtein distance that counts "ovre" for "over" as one typo, not two).
std::size_t edit_distance(std::string_view a, std::string_view b);

// The candidate `word` most probably meant, or "" when none is close enough: within 1 edit
// for words of up to 3 characters, 2 up to 6, 3 beyond, and fewer edits than the word has
// characters; a difference in case alone ("over" for "Over") always counts as close. The
// word itself is never suggested, and words over 64 characters get no suggestion.
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

// "did you mean 'X'?" for the closest match, or "" when there is none.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace comp

// comp — the one spelling-suggestion rule (comp/suggest.h).
#include "comp/suggest.h"

#include <algorithm>
#include <cctype>

namespace comp {

std::size_t edit_distance(std::string_view a, std::string_view b) {
    // Optimal string alignment distance, three rolling rows.
    std::vector<std::size_t> prev2(b.size() + 1), prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                cur[j] = std::min(cur[j], prev2[j - 2] + 1);
        }
        std::swap(prev2, prev);
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

namespace {

bool same_ignoring_case(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
           });
}

}  // namespace

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
    // Long words are not typos of short names, and the distance is quadratic: bound it.
    constexpr std::size_t longest = 64;
    if (word.empty() || word.size() > longest) return {};
    std::size_t limit = word.size() <= 3 ? 1 : word.size() <= 6 ? 2 : 3;
    std::string best;
    std::size_t best_distance = limit + 1;
    for (const auto& c : candidates) {
        if (c.size() > longest || c == word) continue;
        // Case-only differences ("over" vs "Over") are always worth suggesting.
        std::size_t d = same_ignoring_case(word, c) ? 0 : edit_distance(word, c);
        if (d < best_distance && d < word.size()) {
            best_distance = d;
            best = c;
        }
    }
    return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
    std::string m = closest_match(word, candidates);
    return m.empty() ? std::string{} : "did you mean '" + m + "'?";
}

}  // namespace comp

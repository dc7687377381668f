// comp (the command) — the --frames list and the --task share of it (frames.h).
#include "frames.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>

#include "comp/error.h"

#include "usage.h"

namespace comp::cli {

namespace {

const char* const list_example = "--frames: expected A-B (e.g. 1-48, 1-48x2, 1,5,10-20), got '";

bool all_digits(const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// A whole number in [0, limit]; `what` and `text` name it in the error.
long long parse_count(const std::string& s, const std::string& text, long long limit, const std::string& what) {
    if (!all_digits(s)) throw UsageError{list_example + text + "'"};
    long long v = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || v > limit) throw UsageError{"--frames " + text + ": " + what + " " + s + " is past " +
                                                         (what == "frame" ? "the last frame number, " : "") +
                                                         std::to_string(limit)};
    return v;
}

// One item of the list: N, A-B or A-BxS.
struct Span {
    long long first = 0, last = 0, step = 1;
    long long count() const { return (last - first) / step + 1; }
};

Span parse_span(const std::string& item, const std::string& text) {
    Span s;
    // Frame numbers are non-negative, so a '-' after the first character separates A and B.
    const auto dash = item.find('-', 1);
    const auto x = item.find('x', dash == std::string::npos ? 0 : dash);
    if (dash == std::string::npos && x != std::string::npos) throw UsageError{list_example + text + "'"};
    s.first = parse_count(item.substr(0, dash), text, max_frame_number, "frame");
    if (dash == std::string::npos) {
        s.last = s.first;
        return s;
    }
    s.last = parse_count(item.substr(dash + 1, x == std::string::npos ? std::string::npos : x - dash - 1), text,
                         max_frame_number, "frame");
    if (x != std::string::npos) {
        s.step = parse_count(item.substr(x + 1), text, max_frame_number, "step");
        if (s.step < 1) throw UsageError{"--frames " + text + ": the step of " + item + " must be at least 1"};
    }
    if (s.last < s.first) throw UsageError{"--frames: the range " + item + " runs backwards"};
    return s;
}

std::vector<std::string> split_items(const std::string& text) {
    std::vector<std::string> items;
    std::string item;
    for (char c : text + ",") {
        if (c != ',' && c != ' ') {
            item += c;
            continue;
        }
        if (item.empty() && c == ',') throw UsageError{list_example + text + "'"};
        if (!item.empty()) items.push_back(item);
        item.clear();
    }
    if (items.empty()) throw UsageError{list_example + text + "'"};
    return items;
}

}  // namespace

std::vector<int> parse_frame_list(const std::string& text) {
    std::vector<Span> spans;
    long long total = 0;  // counted before expanding: 1-1000000000 must fail at once
    for (const std::string& item : split_items(text)) {
        spans.push_back(parse_span(item, text));
        total += spans.back().count();
        if (total > max_frames_per_run)
            throw UsageError{"--frames " + text + ": " + std::to_string(total) + " frames, more than " +
                             std::to_string(max_frames_per_run) + " in one run (split the range into several runs)"};
    }
    std::vector<int> frames;
    frames.reserve(std::size_t(total));
    for (const Span& s : spans)
        for (long long f = s.first; f <= s.last; f += s.step) frames.push_back(int(f));
    std::vector<int> sorted = frames;
    std::sort(sorted.begin(), sorted.end());
    if (auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
        throw UsageError{"--frames " + text + ": frame " + std::to_string(*twice) +
                         " is listed twice (its output would be written twice)"};
    return frames;
}

std::string format_frame_list(const std::vector<int>& frames) {
    std::string out;
    for (std::size_t i = 0; i < frames.size();) {
        // The longest run from frames[i] with one step; a run of two is written as two items.
        std::size_t j = i + 1;
        const long long step = j < frames.size() ? (long long)frames[j] - frames[i] : 0;
        while (step > 0 && j + 1 < frames.size() && (long long)frames[j + 1] - frames[j] == step) ++j;
        if (!out.empty()) out += ",";
        if (step <= 0 || j - i < 2) {
            out += std::to_string(frames[i]);
            ++i;
            continue;
        }
        out += std::to_string(frames[i]);
        out += '-';
        out += std::to_string(frames[j]);
        if (step > 1) out += 'x' + std::to_string(step);
        i = j + 1;
    }
    return out;
}

Task parse_task(const std::string& text) {
    const auto slash = text.find('/');
    const std::string bad = "--task: expected I/N (task I of N, 1 <= I <= N, e.g. $SLURM_ARRAY_TASK_ID/4), got '" +
                            text + "'";
    if (slash == std::string::npos) throw UsageError{bad};
    const std::string i = text.substr(0, slash), n = text.substr(slash + 1);
    if (!all_digits(i) || !all_digits(n) || i.size() > 7 || n.size() > 7) throw UsageError{bad};
    Task t;
    t.index = std::stoi(i);
    t.count = std::stoi(n);
    if (t.count < 1 || t.count > max_frames_per_run || t.index < 1 || t.index > t.count) throw UsageError{bad};
    return t;
}

std::vector<int> task_frames(const std::vector<int>& frames, const Task& task) {
    const std::size_t n = std::size_t(task.count);
    const std::size_t chunk = task.chunk > 0 ? std::size_t(task.chunk) : std::max<std::size_t>(1, (frames.size() + n - 1) / n);
    std::vector<int> mine;
    for (std::size_t start = 0, c = 0; start < frames.size(); start += chunk, ++c)
        if (c % n == std::size_t(task.index - 1))
            for (std::size_t k = start; k < std::min(frames.size(), start + chunk); ++k) mine.push_back(frames[k]);
    return mine;
}

}  // namespace comp::cli

namespace comp::cli {

std::vector<int> frames_missing_inputs(const std::vector<int>& frames, const FrameFiles& inputs,
                                       const std::function<void(const std::string&)>& check) {
    std::vector<int> missing;
    std::set<std::string> said;
    for (int f : frames) {
        bool complete = true;
        for (const std::string& path : inputs(f)) {
            try {
                check(path);
            } catch (const comp::Error& e) {
                complete = false;
                if (said.insert(path).second) std::cerr << "comp: " << e.what() << "\n";
            }
        }
        if (!complete) missing.push_back(f);
    }
    return missing;
}

bool outputs_up_to_date(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
    namespace fs = std::filesystem;
    std::error_code ec;
    std::optional<fs::file_time_type> oldest_output;
    for (const std::string& out : outputs) {
        if (!fs::is_regular_file(out, ec) || fs::file_size(out, ec) == 0 || ec) return false;
        const fs::file_time_type t = fs::last_write_time(out, ec);
        if (ec) return false;
        oldest_output = oldest_output ? std::min(*oldest_output, t) : t;
    }
    for (const std::string& in : inputs) {
        const fs::file_time_type t = fs::last_write_time(in, ec);
        if (ec || !oldest_output || t >= *oldest_output) return false;
    }
    return oldest_output.has_value();
}

std::vector<std::string> load_frame_patterns(const expr::Script& script) {
    std::vector<std::string> out;
    for (expr::ExprId call : script.checked.live_calls) {
        const expr::CheckedExpr& c = script.checked.at(call);
        if (!c.function || c.function->kind != expr::FunctionKind::Load || c.args.path < 0) continue;
        const std::string& path = script.ast.at(c.args.path).text;
        if (expr::has_frame_pattern(path) && std::find(out.begin(), out.end(), path) == out.end()) out.push_back(path);
    }
    return out;
}

}  // namespace comp::cli

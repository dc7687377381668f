// comp::raster — parsing scene JSON under the nesting limit, with errors that say where.
#include "raster/scene_json.h"

#include <cstddef>
#include <cstdint>
#include <vector>

#include "comp/error.h"
#include "raster/scene_limits.h"

namespace comp::raster {

namespace {

using json = nlohmann::json;

// The JSON path of the value being parsed, kept up to date from the parser's events, in
// the form scene errors use: objects[2].material.
class PathTracker {
  public:
    // The parser callback: follows the path, and stops a value nested too deeply before
    // it is built (nlohmann's parser itself does not recurse, but walks of the value do).
    bool on_event(json::parse_event_t event, const json& parsed, const std::string& source) {
        switch (event) {
            case json::parse_event_t::object_start:
            case json::parse_event_t::array_start:
                if (steps_.size() >= std::size_t(limits::max_json_depth))
                    throw Error(source + ": " + path(8) + ": invalid JSON: nested more than " +
                                std::to_string(limits::max_json_depth) + " levels deep");
                steps_.push_back({event == json::parse_event_t::array_start, 0, {}});
                break;
            case json::parse_event_t::key: steps_.back().key = parsed.get<std::string>(); break;
            case json::parse_event_t::object_end:
            case json::parse_event_t::array_end:
                steps_.pop_back();
                next_element();
                break;
            case json::parse_event_t::value: next_element(); break;
        }
        return true;
    }
    // "(top level)" before the first key; only the first `steps` steps, then "...".
    std::string path(std::size_t steps = SIZE_MAX) const {
        std::string p;
        for (const Step& s : steps_) {
            if (steps-- == 0) return p + "...";
            if (s.array) p += "[" + std::to_string(s.index) + "]";
            else if (!s.key.empty()) p += (p.empty() ? "" : ".") + s.key;
        }
        return p.empty() ? "(top level)" : p;
    }

  private:
    struct Step {
        bool array;
        std::size_t index;  // arrays: the element being read
        std::string key;    // objects: the key being read
    };
    void next_element() {
        if (!steps_.empty() && steps_.back().array) ++steps_.back().index;
    }
    std::vector<Step> steps_;
};

// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string plain(const json::exception& e) {
    std::string what = e.what();
    auto pos = what.find("] ");
    return pos == std::string::npos ? what : what.substr(pos + 2);
}

}  // namespace

json parse_scene_json(const std::string& text, const std::string& source) {
    PathTracker tracker;
    auto callback = [&](int, json::parse_event_t event, json& parsed) { return tracker.on_event(event, parsed, source); };
    try {
        return json::parse(text, callback);
    } catch (const json::parse_error& e) {
        // nlohmann says where ("parse error at line 3, column 5: ..."); the path says in what.
        std::string in = tracker.path() == "(top level)" ? "" : " (while reading " + tracker.path() + ")";
        throw Error(source + ": (top level): invalid JSON: " + plain(e) + in);
    } catch (const json::exception& e) {
        // A number out of range of a double ("number overflow parsing '1e999'") and the like.
        throw Error(source + ": " + tracker.path() + ": invalid JSON: " + plain(e));
    }
}

}  // namespace comp::raster

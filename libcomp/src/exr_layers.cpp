// comp — layers and parts: which channels of which part an input means (exr_layers.h).
#include "exr_layers.h"

#include <algorithm>
#include <charconv>

#include "comp/error.h"

namespace comp::exr {
namespace {

// The layer of a channel name: everything before the last dot ("" for "R").
std::string layer_of(const std::string& name) {
    const auto dot = name.rfind('.');
    return dot == std::string::npos ? std::string() : name.substr(0, dot);
}

std::string join(const std::vector<std::string>& names, const char* empty_as) {
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + (n.empty() ? std::string(empty_as) : "'" + n + "'");
    return out;
}

}  // namespace

Role layer_channel_role(const std::string& name, const std::string& layer) {
    if (layer_of(name) != layer) return Role::None;
    return channel_role(layer.empty() ? name : name.substr(layer.size() + 1));
}

std::vector<std::string> colour_layers(const std::vector<std::string>& channels) {
    std::vector<std::string> layers;
    for (const auto& c : channels) {
        const std::string l = layer_of(c);
        if (std::find(layers.begin(), layers.end(), l) != layers.end()) continue;
        if (find_roles(channels, l).has_colour()) layers.push_back(l);
    }
    std::stable_partition(layers.begin(), layers.end(), [](const std::string& l) { return l.empty(); });
    return layers;
}

RoleIndex find_roles(const std::vector<std::string>& channels, const std::string& layer) {
    RoleIndex r;
    for (int i = 0; i < int(channels.size()); ++i) {
        const Role role = layer_channel_role(channels[i], layer);
        if (role != Role::None && r.of[int(role)] < 0) r.of[int(role)] = i;
    }
    for (Role shared : {Role::A, Role::Z})
        if (!layer.empty() && r[shared] < 0)
            for (int i = 0; i < int(channels.size()) && r[shared] < 0; ++i)
                if (layer_channel_role(channels[i], "") == shared) r.of[int(shared)] = i;
    return r;
}

void require_layer(const std::string& path, const std::vector<std::string>& channels, const std::string& layer) {
    if (layer.empty() || find_roles(channels, layer).has_colour()) return;
    throw IoError(path, "no layer '" + layer + "' with colour channels (" + layer + ".R,G,B or " + layer +
                            ".Y); the file's layers: " + join(colour_layers(channels), "the main layer (R,G,B)"));
}

int choose_part(const std::string& path, const std::vector<PartInfo>& parts, const std::string& requested,
                std::string& note) {
    note.clear();
    std::vector<std::string> names;
    for (const auto& p : parts) names.push_back(p.name);
    const std::string listing = join(names, "(unnamed)");
    if (!requested.empty()) {
        for (int i = 0; i < int(parts.size()); ++i)
            if (parts[i].name == requested) return i;
        int index = -1;
        auto [end, ec] = std::from_chars(requested.data(), requested.data() + requested.size(), index);
        if (ec == std::errc() && end == requested.data() + requested.size() && index >= 0 && index < int(parts.size()))
            return index;
        throw IoError(path, "no part '" + requested + "': the file's " + std::to_string(parts.size()) +
                                " part(s) are " + listing + " (a name, or an index from 0)");
    }
    if (parts.size() <= 1) return 0;
    std::vector<int> with_colour;
    for (int i = 0; i < int(parts.size()); ++i)
        if (find_roles(parts[i].channels, "").has_colour()) with_colour.push_back(i);
    if (with_colour.size() > 1)
        throw IoError(path, "has " + std::to_string(parts.size()) + " parts (" + listing + "), " +
                                std::to_string(with_colour.size()) +
                                " of them with R,G,B: say which one (load(..., part=\"NAME\"), or --part NAME=PART)");
    const int chosen = with_colour.empty() ? 0 : with_colour.front();
    note = "part " + std::to_string(chosen) + (parts[chosen].name.empty() ? "" : " ('" + parts[chosen].name + "')") +
           " of " + std::to_string(parts.size()) + " (" + listing + ")";
    return chosen;
}

}  // namespace comp::exr

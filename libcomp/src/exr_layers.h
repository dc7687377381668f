// comp — which channels and which part of a file an input means (internal to libcomp).
//
// A render's EXR holds more than one picture: AOV layers in one part ("diffuse.R",
// "specular.G", ...), and in multi-part files several parts (stereo views, one part per
// layer). ReadOptions::layer and ::part say which picture an input is; these rules are the
// one place that turns them into channels and a part, shared by the fast EXR path, its
// OpenEXR fallback and the OpenImageIO module, so every path picks the same channels.
#pragma once

#include <string>
#include <vector>

#include "exr_io.h"

namespace comp::exr {

// The role of channel `name` within `layer` ("" is the file's main layer, the channels
// without a dot): for layer "diffuse", "diffuse.R" is R and "R" or "specular.R" is None.
Role layer_channel_role(const std::string& name, const std::string& layer);

// The layers that hold colour (R,G,B or Y) among `channels`, "" (the main layer) first if
// present, then in file order: what an error lists when a layer is not found.
std::vector<std::string> colour_layers(const std::vector<std::string>& channels);

// For each Role (R, G, B, A, Y, Z) the index in `channels` of the first channel with that
// role in `layer`, -1 where none. A layer without an alpha of its own takes the main
// layer's A (an AOV is premultiplied by the beauty's alpha, as Nuke's Shuffle keeps
// rgba.alpha), and one without a Z of its own the main Z (an AOV is of the beauty's
// surfaces, so its depth is theirs).
struct RoleIndex {
    int of[6] = {-1, -1, -1, -1, -1, -1};
    int operator[](Role r) const { return of[int(r)]; }
    bool has_colour() const { return (of[0] >= 0 && of[1] >= 0 && of[2] >= 0) || of[int(Role::Y)] >= 0; }
};
RoleIndex find_roles(const std::vector<std::string>& channels, const std::string& layer);

// Throws IoError naming `path` when `layer` is given but holds no colour channels,
// listing the layers the file has.
void require_layer(const std::string& path, const std::vector<std::string>& channels, const std::string& layer);

// One part of a multi-part file, as the chooser sees it.
struct PartInfo {
    std::string name;
    std::vector<std::string> channels;
};

// The part an input means: `requested` is a part name or index ("" without a choice).
// Without a choice a one-part file is part 0; several parts of which exactly one holds the
// main layer's colour give that one, none give part 0, and two or more (stereo views "left"
// and "right", say) are ambiguous: IoError listing the parts. `note` says which part was
// taken of several, for -v. Throws IoError for an unknown name or index.
int choose_part(const std::string& path, const std::vector<PartInfo>& parts, const std::string& requested,
                std::string& note);

}  // namespace comp::exr

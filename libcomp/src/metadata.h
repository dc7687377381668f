// comp — reading and writing metadata (comp/metadata.h) with OpenEXR (internal).
#pragma once

#include <ImfForward.h>

#include <string>

#include "comp/metadata.h"

namespace comp::detail {

// The attributes of part `part` of the EXR at `path` that describe the picture (empty when
// OpenEXR cannot read the header: the pixel path reports that).
Metadata read_exr_metadata(const std::string& path, int part);

// Adds the attributes to `header`, replacing those of the same name.
void add_metadata(Imf::Header& header, const Metadata& metadata);

}  // namespace comp::detail

// comp — what a file says about its picture besides the pixels, carried from an input to an
// output: the EXR header's timecode, framesPerSecond, worldToCamera, worldToNDC,
// chromaticities, owner, comments, capDate, ... — every attribute except those comp decides
// itself when it writes (channels, windows, compression, line order, tiles, part name and
// type). It travels beside the Image, not in it (docs/design.md says why): ReadReport has
// the input's, WriteOptions the output's, and pass_through_input() (comp/pass_through.h)
// says which input a result keeps it from.
#pragma once

#include <memory>
#include <string>
#include <vector>


namespace comp {

class Metadata {
  public:
    bool empty() const;
    // The attributes' names, in the file's (alphabetical) order.
    std::vector<std::string> names() const;

    struct Attributes;  // libcomp's own: OpenEXR's attribute values
    std::shared_ptr<const Attributes> attributes;
};

}  // namespace comp

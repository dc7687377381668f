// comp — metadata carried from inputs to outputs (comp/metadata.h, metadata.h).
#include "metadata.h"

#include <ImfAttribute.h>
#include <ImfHeader.h>
#include <ImfMultiPartInputFile.h>

#include <cstring>
#include <utility>


namespace comp {

struct Metadata::Attributes {
    std::vector<std::pair<std::string, std::unique_ptr<Imf::Attribute>>> values;
};

bool Metadata::empty() const { return !attributes || attributes->values.empty(); }

std::vector<std::string> Metadata::names() const {
    std::vector<std::string> out;
    if (attributes)
        for (const auto& [name, value] : attributes->values) out.push_back(name);
    return out;
}

namespace detail {
namespace {

// What comp's writer decides for itself: the layout of the pixels, not the picture.
bool is_layout(const char* name) {
    static const char* const layout[] = {"channels", "compression", "dataWindow", "displayWindow",
                                         "lineOrder", "tiles", "type", "name", "chunkCount",
                                         "version", "maxSamplesPerPixel", "dwaCompressionLevel", "view"};
    for (const char* l : layout)
        if (std::strcmp(l, name) == 0) return true;
    return false;
}

}  // namespace

Metadata read_exr_metadata(const std::string& path, int part) {
    Metadata m;
    try {
        Imf::MultiPartInputFile file(path.c_str(), 1);
        const Imf::Header& h = file.header(part);
        auto attrs = std::make_shared<Metadata::Attributes>();
        for (auto it = h.begin(); it != h.end(); ++it)
            if (!is_layout(it.name())) attrs->values.emplace_back(it.name(), std::unique_ptr<Imf::Attribute>(it.attribute().copy()));
        m.attributes = std::move(attrs);
    } catch (const std::exception&) {
        // The pixel path reads the same header and says what is wrong with it.
    }
    return m;
}

void add_metadata(Imf::Header& header, const Metadata& metadata) {
    if (!metadata.attributes) return;
    for (const auto& [name, value] : metadata.attributes->values) header.insert(name, *value);
}

}  // namespace detail
}  // namespace comp

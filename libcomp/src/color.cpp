// comp — colour conversion through OpenColorIO.
#include "color.h"

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstdlib>
#include <initializer_list>
#include <map>
#include <mutex>
#include <sstream>
#include <tuple>

#include "comp/error.h"
#include "comp_builtin_ocio.h"

namespace OCIO = OCIO_NAMESPACE;

namespace comp::color {
namespace {

std::mutex cache_mutex;

// One loaded config, with the processors made from it so far.
struct Loaded {
    OCIO::ConstConfigRcPtr config;
    std::string origin;  // how messages name the config
    std::map<std::pair<std::string, std::string>, OCIO::ConstCPUProcessorRcPtr> processors;
};

// Configs by the $OCIO value that selected them ("" = built-in). Never evicted: a process
// sees a handful of values at most, and processors handed out stay valid.
std::map<std::string, Loaded>& configs() {
    static std::map<std::string, Loaded> m;
    return m;
}

// $OCIO values of the form ocio://NAME name configs built into OpenColorIO 2.2 and later.
bool names_builtin_config(const std::string& value) { return value.rfind("ocio://", 0) == 0; }

OCIO::ConstConfigRcPtr load_config(const std::string& key, const std::string& origin) {
    if (key.empty()) {
        std::istringstream text(comp_builtin_ocio_config);
        return OCIO::Config::CreateFromStream(text);
    }
#if OCIO_VERSION_HEX < 0x02020000
    // OpenColorIO before 2.2 takes "ocio://default" for a file name and says only that it
    // cannot read it.
    if (names_builtin_config(key))
        throw Error(origin + ": configs built into OpenColorIO (ocio://...) need OpenColorIO 2.2 or later, and comp "
                    "is built with " OCIO_VERSION_STR "; point $OCIO at a config file instead");
#endif
    return OCIO::Config::CreateFromFile(key.c_str());
}

// The active config's cache entry; cache_mutex must be held.
Loaded& active_locked() {
    const char* env = std::getenv("OCIO");
    std::string key = env ? env : "";
    auto& m = configs();
    auto it = m.find(key);
    if (it != m.end()) return it->second;
    Loaded loaded;
    loaded.origin = key.empty() ? "comp's built-in OpenColorIO config" : "OpenColorIO config '" + key + "' (from $OCIO)";
    try {
        loaded.config = load_config(key, loaded.origin);
        loaded.config->validate();
    } catch (const OCIO::Exception& e) {
        throw Error(loaded.origin + ": " + e.what());
    }
    return m.emplace(key, std::move(loaded)).first->second;
}

std::vector<std::string> names_of(const OCIO::ConstConfigRcPtr& config) {
    std::vector<std::string> out;
    int n = config->getNumColorSpaces();
    for (int i = 0; i < n; ++i) out.emplace_back(config->getColorSpaceNameByIndex(i));
    return out;
}

std::string known_spaces(const Loaded& loaded) {
    std::string known;
    for (const std::string& n : names_of(loaded.config)) known += (known.empty() ? "" : ", ") + n;
    return known;
}

std::string canonical_locked(Loaded& loaded, const std::string& name) {
    // getColorSpace resolves aliases and role names as well as names.
    OCIO::ConstColorSpaceRcPtr cs = name.empty() ? nullptr : loaded.config->getColorSpace(name.c_str());
    if (!cs) throw Error("unknown colour space '" + name + "' (known: " + known_spaces(loaded) + ")");
    return cs->getName();
}

// The space the first of `roles` that the config defines names, or "" when it has none.
std::string first_role_locked(Loaded& loaded, std::initializer_list<const char*> roles) {
    for (const char* role : roles)
        if (loaded.config->hasRole(role)) return canonical_locked(loaded, role);
    return {};
}

OCIO::ConstCPUProcessorRcPtr processor(const std::string& from, const std::string& to) {
    std::lock_guard lock(cache_mutex);
    Loaded& loaded = active_locked();
    std::pair key{canonical_locked(loaded, from), canonical_locked(loaded, to)};
    auto it = loaded.processors.find(key);
    if (it != loaded.processors.end()) return it->second;
    try {
        OCIO::ConstProcessorRcPtr p = loaded.config->getProcessor(key.first.c_str(), key.second.c_str());
        // LOSSLESS: only rewrites that keep results exact (identities, composing
        // matrices/exponents); no fast pow/log approximation, no LUT baking, so an 8-bit
        // sRGB value survives decode + encode exactly.
        auto cpu = p->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32,
                                               OCIO::OPTIMIZATION_LOSSLESS);
        return loaded.processors.emplace(key, cpu).first->second;
    } catch (const OCIO::Exception& e) {
        throw Error("colour conversion '" + from + "' -> '" + to + "': " + e.what());
    }
}

}  // namespace

std::vector<std::string> names() {
    std::lock_guard lock(cache_mutex);
    return names_of(active_locked().config);
}

std::string canonical(const std::string& name) {
    std::lock_guard lock(cache_mutex);
    return canonical_locked(active_locked(), name);
}

std::string working_space() {
    std::lock_guard lock(cache_mutex);
    Loaded& loaded = active_locked();
    std::string space = first_role_locked(loaded, {OCIO::ROLE_SCENE_LINEAR});
    if (space.empty())
        throw Error(loaded.origin + " has no scene_linear role, which names comp's working space; its colour spaces: " +
                    known_spaces(loaded));
    return space;
}

std::string default_space(const std::string& path, bool float_values) {
    {
        std::lock_guard lock(cache_mutex);
        Loaded& loaded = active_locked();
        // OCIO v2 file rules first, where one says more than the Default rule (which every
        // config has, and which points at the default role, not at a choice about this file).
        if (!loaded.config->filepathOnlyMatchesDefaultRule(path.c_str()))
            return canonical_locked(loaded, loaded.config->getColorSpaceFromFilepath(path.c_str()));
        if (!float_values) {
            // Nuke reads 8-bit files in matte_paint (comp: every integer file; Nuke's 16-bit
            // texture_paint is a log space in the ACES 1.2 config, which no PNG is in).
            std::string space = first_role_locked(loaded, {OCIO::ROLE_MATTE_PAINT, OCIO::ROLE_COLOR_PICKING,
                                                           OCIO::ROLE_TEXTURE_PAINT});
            if (space.empty() && loaded.config->getColorSpace("sRGB")) space = canonical_locked(loaded, "sRGB");
            if (space.empty())
                throw Error(loaded.origin + " says nothing about integer (8/16-bit) files: no file rule matches, and it "
                            "has no matte_paint, color_picking or texture_paint role and no 'sRGB' space; name the "
                            "file's space (--colorspace NAME=SPACE); its colour spaces: " + known_spaces(loaded));
            return space;
        }
    }
    return working_space();
}

bool is_identity(const std::string& from, const std::string& to) {
    return processor(from, to)->isNoOp();
}

void convert(float* rgba, std::size_t count, const std::string& from, const std::string& to) {
    OCIO::ConstCPUProcessorRcPtr cpu = processor(from, to);
    if (cpu->isNoOp() || count == 0) return;
    // A span of pixels described as RGB with a 16-byte pixel stride, so OCIO reads and
    // writes three floats per pixel and the alpha float is never touched.
    auto apply = [&](std::size_t begin, std::size_t end) {
        OCIO::PackedImageDesc desc(rgba + begin * 4, long(end - begin), 1, OCIO::CHANNEL_ORDERING_RGB,
                                   OCIO::BIT_DEPTH_F32, sizeof(float), 4 * sizeof(float),
                                   std::ptrdiff_t(end - begin) * 4 * sizeof(float));
        cpu->apply(desc);
    };
    constexpr std::size_t grain = 16384;
    if (count <= grain) {
        apply(0, count);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { apply(r.begin(), r.end()); });
}

std::optional<ExponentCurve> exponent_curve(const std::string& space) {
    std::lock_guard lock(cache_mutex);
    const OCIO::ConstConfigRcPtr& config = active_locked().config;
    OCIO::ConstColorSpaceRcPtr cs = space.empty() ? nullptr : config->getColorSpace(space.c_str());
    OCIO::ConstColorSpaceRcPtr work = config->getColorSpace(OCIO::ROLE_SCENE_LINEAR);
    if (!cs || !work) return std::nullopt;
    // The working space must be the reference itself, and `space` one curve away from it.
    if (work->getTransform(OCIO::COLORSPACE_DIR_TO_REFERENCE) || work->getTransform(OCIO::COLORSPACE_DIR_FROM_REFERENCE) ||
        cs->getTransform(OCIO::COLORSPACE_DIR_FROM_REFERENCE) || cs->getReferenceSpaceType() != work->getReferenceSpaceType())
        return std::nullopt;
    auto curve = OCIO::DynamicPtrCast<const OCIO::ExponentWithLinearTransform>(
        cs->getTransform(OCIO::COLORSPACE_DIR_TO_REFERENCE));
    if (!curve || curve->getDirection() != OCIO::TRANSFORM_DIR_FORWARD ||
        curve->getNegativeStyle() != OCIO::NEGATIVE_LINEAR)
        return std::nullopt;
    double gamma[4], offset[4];
    curve->getGamma(gamma);
    curve->getOffset(offset);
    if (gamma[0] != gamma[1] || gamma[0] != gamma[2] || offset[0] != offset[1] || offset[0] != offset[2])
        return std::nullopt;
    return ExponentCurve{gamma[0], offset[0]};
}

}  // namespace comp::color

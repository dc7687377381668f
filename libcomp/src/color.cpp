// comp — colour conversion through OpenColorIO.
#include "color.h"

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstdlib>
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
    std::map<std::pair<std::string, std::string>, OCIO::ConstCPUProcessorRcPtr> processors;
};

// Configs by the $OCIO value that selected them ("" = built-in). Never evicted: a process
// sees a handful of values at most, and processors handed out stay valid.
std::map<std::string, Loaded>& configs() {
    static std::map<std::string, Loaded> m;
    return m;
}

// The active config's cache entry; cache_mutex must be held.
Loaded& active_locked() {
    const char* env = std::getenv("OCIO");
    std::string key = env ? env : "";
    auto& m = configs();
    auto it = m.find(key);
    if (it != m.end()) return it->second;
    Loaded loaded;
    try {
        if (key.empty()) {
            std::istringstream text(comp_builtin_ocio_config);
            loaded.config = OCIO::Config::CreateFromStream(text);
        } else {
            loaded.config = OCIO::Config::CreateFromFile(key.c_str());
        }
        loaded.config->validate();
    } catch (const OCIO::Exception& e) {
        throw Error(key.empty() ? std::string("comp's built-in OpenColorIO config: ") + e.what()
                                : "OpenColorIO config '" + key + "' (from $OCIO): " + e.what());
    }
    return m.emplace(key, std::move(loaded)).first->second;
}

std::vector<std::string> names_of(const OCIO::ConstConfigRcPtr& config) {
    std::vector<std::string> out;
    int n = config->getNumColorSpaces();
    for (int i = 0; i < n; ++i) out.emplace_back(config->getColorSpaceNameByIndex(i));
    return out;
}

std::string canonical_locked(Loaded& loaded, const std::string& name) {
    // getColorSpace resolves aliases and role names as well as names.
    OCIO::ConstColorSpaceRcPtr cs = name.empty() ? nullptr : loaded.config->getColorSpace(name.c_str());
    if (!cs) {
        std::string known;
        for (const std::string& n : names_of(loaded.config)) known += (known.empty() ? "" : ", ") + n;
        throw Error("unknown colour space '" + name + "' (known: " + known + ")");
    }
    return cs->getName();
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

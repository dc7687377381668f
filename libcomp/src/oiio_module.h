// comp — the OpenImageIO module (internal to libcomp): what libcomp_oiio.so provides, and
// the loader that finds it.
//
// Everything OpenImageIO does for comp (every format but the EXR files comp's own path
// decodes) lives in libcomp/oiio/, built as a module that libcomp loads the first time a
// file needs it: Debian's OpenImageIO pulls in some 250 libraries, about a second and
// 120 MB per process, which EXR-only work never pays. The module applies the same policy
// (io_policy.h) and carries out the same output plans (output_plan.h) as libcomp.
#pragma once

#include <string>

#include "atomic_file.h"
#include "comp/image.h"
#include "comp/io.h"
#include "output_plan.h"

namespace comp::detail {

// The module's entry points, returned by its comp_oiio_plugin().
struct OiioPlugin {
    Image (*read)(const std::string& path, const ReadOptions& options, ReadReport& report);
    // The channels OpenImageIO's writer for `ext` stores: 4 when the format has alpha, else
    // 3. Throws IoError naming `path` when no writer takes the extension.
    int (*writer_channels)(const std::string& path, const std::string& ext);
    // Writes `image` into `file` (whose target is plan.path) as the plan says, counting in
    // `report` what the type loses; the caller commits the file.
    void (*write)(const Image& image, const OutputPlan& plan, AtomicFile& file, WriteReport& report);
};

// Loads the module on first use (from the folder libcomp itself was loaded from); throws
// comp::Error saying what is missing when it cannot.
const OiioPlugin& oiio();

}  // namespace comp::detail

extern "C" const comp::detail::OiioPlugin* comp_oiio_plugin();

// comp — loading the OpenImageIO module, libcomp_oiio.so (oiio_module.h says why it is one).
#include "oiio_module.h"

#include <dlfcn.h>

#include <filesystem>

#include "comp/error.h"

namespace comp::detail {

// Finds libcomp_oiio.so beside the libcomp that is running (build tree and install alike).
const OiioPlugin& oiio() {
    static const OiioPlugin* plugin = [] {
        Dl_info self{};
        std::string dir;
        if (dladdr(reinterpret_cast<void*>(&oiio), &self) && self.dli_fname)
            dir = std::filesystem::path(self.dli_fname).parent_path().string();
        const std::string file = (dir.empty() ? std::string() : dir + "/") + "libcomp_oiio.so";
        void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) throw Error("cannot load comp's OpenImageIO support " + file + ": " + dlerror());
        auto entry = reinterpret_cast<const OiioPlugin* (*)()>(dlsym(handle, "comp_oiio_plugin"));
        if (!entry) throw Error(file + ": no comp_oiio_plugin entry point");
        return entry();
    }();
    return *plugin;
}

}  // namespace comp::detail

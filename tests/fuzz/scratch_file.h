// The file a fuzz input goes through, for the readers that take a path (OpenEXRCore, libspng
// and libjpeg read files as comp does): one per process in the system's temporary folder,
// named by the target and the process id, rewritten for each input.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace comp::fuzz {

// "<temporary folder>/comp-<target>-fuzz-<pid><extension>".
inline std::string scratch_path(const std::string& target, const std::string& extension) {
    return (std::filesystem::temp_directory_path() /
            ("comp-" + target + "-fuzz-" + std::to_string(::getpid()) + extension))
        .string();
}

// Writes the input to `path`; false when it could not be written whole (the input is skipped).
inline bool write_scratch(const std::string& path, const std::uint8_t* data, std::size_t size) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return false;
    const bool ok = std::fwrite(data, 1, size, f) == size;
    return std::fclose(f) == 0 && ok;
}

}  // namespace comp::fuzz

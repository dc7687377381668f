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

class ScratchFile {
  public:
    // "<temporary folder>/comp-<target>-fuzz-<pid><extension>".
    ScratchFile(const std::string& target, const std::string& extension)
        : path_((std::filesystem::temp_directory_path() /
                 ("comp-" + target + "-fuzz-" + std::to_string(::getpid()) + extension))
                    .string()) {}

    const std::string& path() const { return path_; }

    // Writes the input to the file; false when it could not be written whole (the input is
    // skipped).
    bool write(const std::uint8_t* data, std::size_t size) const {
        std::FILE* f = std::fopen(path_.c_str(), "wb");
        if (!f) return false;
        const bool ok = std::fwrite(data, 1, size, f) == size;
        return std::fclose(f) == 0 && ok;
    }

  private:
    std::string path_;
};

}  // namespace comp::fuzz

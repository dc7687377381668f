// comp — atomic output files (internal to libcomp).
//
// The one place that keeps comp's promise about outputs: no half-written file, and an
// existing file is never clobbered by a failed write. Every writer (write() for whole
// images, the EXR band sink, the OpenImageIO module) writes into an AtomicFile: a temporary
// beside the target, renamed over it by commit() once the writer has finished, and removed
// when the AtomicFile is destroyed without a commit (an exception, an abandoned sink).
#pragma once

#include <string>

namespace comp::detail {

class AtomicFile {
  public:
    // Creates the temporary beside `target` (same folder, so the rename cannot cross file
    // systems; same extension, so writers that choose a format by name choose the same one),
    // with the mode a new file would get under the umask. Throws IoError naming `target`
    // when the folder does not take a new file.
    explicit AtomicFile(std::string target);
    // Removes the temporary unless commit() succeeded.
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& target() const { return target_; }
    // The temporary's name, for writers that open the file themselves.
    const std::string& temporary() const { return temporary_; }

    // Renames the finished temporary over the target. Throws IoError naming the target
    // (and the temporary is removed) when it cannot.
    void commit();

  private:
    std::string target_, temporary_;
    bool committed_ = false;
};

}  // namespace comp::detail

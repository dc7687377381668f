// comp — errors. Library calls report failure by throwing comp::Error, whose message
// names what failed (a file, a field, an operator) and why, ready to show a person.
#pragma once

#include <stdexcept>
#include <string>

namespace comp {

class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// An input could not be read or an output could not be written; the message starts with the path.
class IoError : public Error {
  public:
    IoError(const std::string& path, const std::string& problem)
        : Error(path + ": " + problem), path_(path) {}
    const std::string& path() const { return path_; }

  private:
    std::string path_;
};

// An option asks for something no file can do, whatever is on disk: an unknown data type,
// compression, colour space or output format, or a data type the format cannot store. The
// command reports it as a usage error (exit 2); the message starts with the target path.
class OptionError : public IoError {
  public:
    using IoError::IoError;
};

}  // namespace comp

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

}  // namespace comp

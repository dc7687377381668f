// comp (the command) — what every part of the command shares: the exit statuses and the
// usage error (a bad option value or malformed argument: exit 2, nothing is read or written).
#pragma once

#include <string>

namespace comp::cli {

constexpr int exit_runtime = 1;
constexpr int exit_usage = 2;

struct UsageError {
    std::string message;
};

}  // namespace comp::cli

namespace comp::cli {

// A failure already explained on stderr: exit with `status`, printing nothing more.
struct Reported {
    int status;
};

}  // namespace comp::cli

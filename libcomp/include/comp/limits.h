// comp — size arithmetic that cannot wrap, and the run's memory budget.
//
// Sizes that an input decides (an image's window, a scene's frame, a mesh's face count) are
// computed with checked_mul/checked_add, so a hostile header cannot make a size wrap to a
// small number and the code after it write past a buffer. Before a large allocation whose
// size an input decides, reserve_memory() compares it with one budget for the whole run and
// fails with a message naming what asked for it, instead of std::bad_alloc or the OOM
// killer. docs/limits.md lists every limit and why it is what it is.
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

#include "comp/error.h"

namespace comp {

// A size or count an input asked for is beyond what comp allows: an arithmetic overflow,
// more than the memory budget, or past a documented limit. The message names what was
// computed or asked for; a caller that knows the input (a file, a scene field) rethrows it
// with that name in front.
class LimitError : public Error {
  public:
    using Error::Error;
};

namespace detail {
[[noreturn]] void throw_overflow(std::string_view what, const char* op, std::string a, std::string b);
}

// a * b and a + b for std::size_t or std::int64_t (or any integer type, the same for both
// arguments); throw LimitError "<what>: a x b overflows" when the result does not fit.
template <class T>
T checked_mul(T a, T b, std::string_view what) {
    static_assert(std::is_integral_v<T>);
    T r;
    if (__builtin_mul_overflow(a, b, &r)) detail::throw_overflow(what, " x ", std::to_string(a), std::to_string(b));
    return r;
}
template <class T>
T checked_add(T a, T b, std::string_view what) {
    static_assert(std::is_integral_v<T>);
    T r;
    if (__builtin_add_overflow(a, b, &r)) detail::throw_overflow(what, " + ", std::to_string(a), std::to_string(b));
    return r;
}

// The most bytes one allocation decided by an input may take. The default is 3/4 of the
// machine's memory: the physical memory, or less where the address-space limit (ulimit -v)
// or the container's memory limit (cgroup) is lower. The environment variable COMP_MEMORY
// (e.g. "4G", "512M", "1073741824") replaces the default; set_memory_budget() (the CLI's
// --memory) replaces both. Throws Error when COMP_MEMORY is not a size.
std::size_t memory_budget();
// bytes > 0 sets the budget; 0 goes back to COMP_MEMORY or the default.
void set_memory_budget(std::size_t bytes);
// "4G", "512M", "64K", "1T" (powers of 1024; an optional trailing "B" or "iB") or plain
// bytes, more than zero. Throws Error "<text>: not a memory size (e.g. 4G, 512M)".
std::size_t parse_memory_size(std::string_view text);

// Throws LimitError "<what>: needs N MiB, more than the memory budget of M MiB (raise it
// with --memory or COMP_MEMORY)" when bytes exceed memory_budget(). Called before an
// allocation whose size an input decides; `what` says what is being allocated, as in
// "a 16384 x 16384 shadow map".
void reserve_memory(std::size_t bytes, std::string_view what);

// A limit that a user may raise through the environment: the whole number in `variable`
// (more than zero), or `fallback` when it is unset or empty. Throws Error
// "<variable>: '<text>' is not a positive whole number" for anything else.
template <class T>
T limit_from_environment(const char* variable, T fallback) {
    static_assert(std::is_integral_v<T>);
    const char* text = std::getenv(variable);
    if (!text || !*text) return fallback;
    T value = 0;
    const char* end = text + std::strlen(text);
    auto [stop, ec] = std::from_chars(text, end, value);
    if (ec != std::errc() || stop != end || value < 1)
        throw Error(std::string(variable) + ": '" + text + "' is not a positive whole number");
    return value;
}

}  // namespace comp

// comp — the memory budget (comp/limits.h): where its default comes from, how COMP_MEMORY
// and set_memory_budget() replace it, and the one message every refusal uses.
#include "comp/limits.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <limits>

namespace comp {

namespace detail {
void throw_overflow(std::string_view what, const char* op, std::string a, std::string b) {
    throw LimitError(std::string(what) + ": " + a + op + b + " overflows");
}
}  // namespace detail

namespace {

constexpr std::size_t no_limit = std::numeric_limits<std::size_t>::max();

// A container's memory limit: cgroup v2's memory.max or v1's memory.limit_in_bytes, as a
// container sees its own cgroup at the root. "max" or a huge v1 value means none.
std::size_t cgroup_limit() {
    for (const char* file : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
        std::ifstream in(file);
        unsigned long long v = 0;
        if (in >> v && v > 0) return std::size_t(v);
    }
    return no_limit;
}

// 3/4 of the memory this process can have: the rest is for the program, the libraries,
// the allocations no input decides and the page cache the image files need.
std::size_t default_budget() {
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    std::size_t memory = pages > 0 && page > 0 ? std::size_t(pages) * std::size_t(page) : no_limit;
    struct rlimit as{};
    if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) memory = std::min<std::size_t>(memory, as.rlim_cur);
    memory = std::min(memory, cgroup_limit());
    return memory == no_limit ? no_limit : memory / 4 * 3;
}

std::size_t environment_or_default_budget() {
    const char* env = std::getenv("COMP_MEMORY");
    if (env && *env) {
        try {
            return parse_memory_size(env);
        } catch (const Error& e) {
            throw Error(std::string("COMP_MEMORY: ") + e.what());
        }
    }
    return default_budget();
}

std::atomic<std::size_t> chosen_budget{0};  // set_memory_budget(); 0: not set

// What is asked for is rounded up and the budget down, so a refusal never reads "needs
// 18 MiB, more than the budget of 18 MiB".
constexpr std::size_t mib = std::size_t(1) << 20;
std::string mebibytes_up(std::size_t bytes) { return std::to_string(bytes / mib + (bytes % mib != 0)); }
std::string mebibytes_down(std::size_t bytes) { return std::to_string(bytes / mib); }

}  // namespace

std::size_t memory_budget() {
    if (std::size_t b = chosen_budget.load(std::memory_order_relaxed)) return b;
    static const std::size_t from_environment = environment_or_default_budget();
    return from_environment;
}

void set_memory_budget(std::size_t bytes) { chosen_budget.store(bytes, std::memory_order_relaxed); }

std::size_t parse_memory_size(std::string_view text) {
    auto bad = [&]() -> std::size_t { throw Error("'" + std::string(text) + "' is not a memory size (e.g. 4G, 512M)"); };
    std::size_t value = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end == text.data() || value == 0) return bad();
    std::string unit(end, text.data() + text.size());
    for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (unit.size() == 3 && unit.ends_with("IB")) unit.resize(1);       // "GiB"
    else if (unit.size() == 2 && unit.back() == 'B') unit.resize(1);  // "GB"
    if (unit == "B") unit.clear();
    static constexpr std::string_view units = "KMGT";
    int shift = 0;
    if (!unit.empty()) {
        auto k = units.find(unit);
        if (unit.size() != 1 || k == std::string_view::npos) return bad();
        shift = 10 * int(k + 1);
    }
    if (value > (no_limit >> shift)) return bad();
    return value << shift;
}

void reserve_memory(std::size_t bytes, std::string_view what) {
    std::size_t budget = memory_budget();
    if (bytes <= budget) return;
    throw LimitError(std::string(what) + ": needs " + mebibytes_up(bytes) + " MiB, more than the memory budget of " +
                     mebibytes_down(budget) + " MiB (raise it with --memory or COMP_MEMORY)");
}

}  // namespace comp

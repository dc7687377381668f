// comp — the tile loop: running a compiled Program (program.h) over an output image.
//
// The output's data window is cut into row spans of Program::span pixels; for each span
// every step runs in turn over that span, operands before users, with its value in a small
// per-thread slot buffer (inputs are read in place). A node's value on a span is defined
// only over its *presence*: its extent's slice of the span. Outside it the value is zero by
// the extent rule and is never stored or read. Where one operand is absent, the operator
// table says what happens (passes_alone): the other is copied or the pixel is zero. Because
// this depends only on extents, never on how the extent was cut into spans, evaluating a
// whole DAG at once and evaluating it one node at a time (materializing every intermediate
// at its extent) give the same bits.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "program.h"

namespace comp::detail {
namespace {

// Half-open interval of x on one row.
struct Span {
    int x0 = 0, x1 = 0;
    bool empty() const { return x1 <= x0; }
    bool covers(int s0, int s1) const { return x0 <= s0 && s1 <= x1; }
};

Span row_slice(const Box& extent, int y, int cx0, int cx1) {
    if (y < extent.y0 || y >= extent.y1) return {};
    Span s{std::max(extent.x0, cx0), std::min(extent.x1, cx1)};
    return s.empty() ? Span{} : s;
}

template <typename T>
struct Kernels;
template <>
struct Kernels<float> {
    static BinarySpanFn binary(BinaryOp op) { return binary_span(op); }
};
template <>
struct Kernels<double> {
    static BinarySpanFnD binary(BinaryOp op) { return binary_span_d(op); }
};

template <typename T>
void copy_pixels(const T* from, T* to, int n) {
    if (from != to) std::memmove(to, from, std::size_t(n) * 4 * sizeof(T));
}
// Copies pixels with non-temporal stores (SSE2, in every x86-64): the destination lines
// are not read first and do not displace the caches. Pixels are 16 bytes and images are
// 64-byte aligned, so every store is aligned.
void stream_pixels(const float* from, float* to, int n) {
#if defined(__SSE2__)
    for (int i = 0; i < n; ++i) _mm_stream_ps(to + 4 * i, _mm_loadu_ps(from + 4 * i));
#else
    std::memcpy(to, from, std::size_t(n) * 16);
#endif
}

template <typename T>
void zero_pixels(T* to, int n) {
    std::memset(to, 0, std::size_t(n) * 4 * sizeof(T));
}

// A node's value on the current span: pixel x (inside `at`) is at ptr + (x - at.x0) * 4.
template <typename T>
struct Value {
    const T* ptr = nullptr;
    Span at;
};

// The span being run: pixels [cx0, cx1) of row y, with this thread's slot buffers.
template <typename T>
struct SpanRun {
    const Program& p;
    Image& out;
    T* slots;                 // slot k starts at slots + k * slot_floats
    std::size_t slot_floats;
    int y = 0, cx0 = 0, cx1 = 0;
    const std::vector<const ExactValues*>* exact = nullptr;  // double only: how inputs widen
};

// Evaluates a binary node over its presence `at`, writing to dst (pixel at.x0 first).
template <typename T>
void run_binary(const Step& s, const Value<T>& a, const Value<T>& b, Span at, T* dst) {
    const BinaryOpInfo& row = info(s.binary);
    const auto kernel = Kernels<T>::binary(s.binary);
    int cuts[6] = {at.x0, at.x1, a.at.x0, a.at.x1, b.at.x0, b.at.x1};
    std::sort(cuts, cuts + 6);
    for (int i = 0; i + 1 < 6; ++i) {
        const int s0 = std::max(cuts[i], at.x0), s1 = std::min(cuts[i + 1], at.x1);
        if (s1 <= s0) continue;
        const int len = s1 - s0;
        T* out = dst + std::size_t(s0 - at.x0) * 4;
        const bool in_a = !a.at.empty() && a.at.covers(s0, s1);
        const bool in_b = !b.at.empty() && b.at.covers(s0, s1);
        const T* pa = in_a ? a.ptr + std::size_t(s0 - a.at.x0) * 4 : nullptr;
        const T* pb = in_b ? b.ptr + std::size_t(s0 - b.at.x0) * 4 : nullptr;
        if (in_a && in_b)
            kernel(pa, pb, out, std::size_t(len));
        else if (in_a && passes_alone(row.fa))
            copy_pixels(pa, out, len);
        else if (in_b && passes_alone(row.fb))
            copy_pixels(pb, out, len);
        else
            zero_pixels(out, len);
    }
}

// Runs step i over its presence on the span, leaving its value in values[i].
template <typename T>
void run_step(const SpanRun<T>& r, std::size_t i, std::vector<Value<T>>& values) {
    const Step& s = r.p.steps[i];
    Value<T>& v = values[i];
    v.at = row_slice(s.extent, r.y, r.cx0, r.cx1);
    if (v.at.empty()) return;
    // Where this node writes: its slot (indexed from cx0, so that a node working in place
    // on an operand's slot lines up pixel for pixel), or the output row itself (the root
    // and its in-place chain, float only).
    T* dst;
    if (s.slot >= 0)
        dst = r.slots + std::size_t(s.slot) * r.slot_floats + std::size_t(v.at.x0 - r.cx0) * 4;
    else if (s.in_output)
        dst = reinterpret_cast<T*>(r.out.pixel(v.at.x0, r.y));
    else
        dst = nullptr;
    switch (s.kind) {
        case NodeKind::Clear:
        case NodeKind::Resample: break;  // compiled as an input (program.cpp)
        case NodeKind::Input: {
            const float* src = s.image->pixel(v.at.x0 - s.dx, r.y - s.dy);
            if constexpr (std::is_same_v<T, float>) {
                v.ptr = src;
            } else {
                const ExactValues* exact = r.exact ? (*r.exact)[i] : nullptr;
                if (exact)
                    exact->exact(src, dst, std::size_t(v.at.x1 - v.at.x0));
                else
                    for (int k = 0; k < (v.at.x1 - v.at.x0) * 4; ++k) dst[k] = T(src[k]);
                v.ptr = dst;
            }
            break;
        }
        case NodeKind::Unary: {
            const Value<T>& a = values[std::size_t(s.a)];
            unary_span(s.unary, T(s.parameter), a.ptr, dst, std::size_t(v.at.x1 - v.at.x0));
            v.ptr = dst;
            break;
        }
        case NodeKind::Binary:
            run_binary<T>(s, values[std::size_t(s.a)], values[std::size_t(s.b)], v.at, dst);
            v.ptr = dst;
            break;
    }
}

// The root's value becomes the output pixels (float roots wrote in place); the part of
// the span outside the root's extent is zero.
template <typename T>
void store_root(const SpanRun<T>& r, const Value<T>& root) {
    Image& out = r.out;
    const Span at = row_slice(out.data(), r.y, r.cx0, r.cx1);
    if (root.at.empty()) {
        zero_pixels(out.pixel(at.x0, r.y), at.x1 - at.x0);
        return;
    }
    zero_pixels(out.pixel(at.x0, r.y), root.at.x0 - at.x0);
    zero_pixels(out.pixel(root.at.x1, r.y), at.x1 - root.at.x1);
    float* o = out.pixel(root.at.x0, r.y);
    const int n = root.at.x1 - root.at.x0;
    if constexpr (std::is_same_v<T, float>) {
        if (r.p.store == Store::NonTemporal)
            stream_pixels(root.ptr, o, n);
        else if (root.ptr != o)
            copy_pixels(root.ptr, o, n);
    } else {
        for (int k = 0; k < n * 4; ++k) o[k] = float(root.ptr[k]);
    }
}

constexpr std::size_t line_bytes = 64;

// Where this span's slots start within a cache line, in floats: at the offset of the first
// input it reads in place, pixel x of the slot and of that input sharing one. The kernels
// then align their vector body to whole lines for both (kernels.h, pixels_to_line); a
// numpy array's pixels start 16 bytes into a line, comp's own images at a line start.
template <typename T>
std::size_t slot_shift(const Program& p, int y, int cx0, int cx1) {
    if constexpr (std::is_same_v<T, float>) {
        for (const Step& s : p.steps) {
            const Span at = s.kind == NodeKind::Input ? row_slice(s.extent, y, cx0, cx1) : Span{};
            if (at.empty()) continue;
            const auto x = reinterpret_cast<std::uintptr_t>(s.image->pixel(at.x0 - s.dx, y - s.dy)) -
                           std::uintptr_t(at.x0 - cx0) * 16;
            return x % 16 == 0 ? x % line_bytes / sizeof(float) : 0;
        }
    }
    return 0;
}

// A thread's slot buffers: p.slots slots of slot_floats each (a whole number of lines),
// with a line to spare so that they can start anywhere within one (slot_shift).
template <typename T>
struct Scratch {
    std::vector<T> buffer;
    T* at(std::size_t shift_floats) {
        const auto base = reinterpret_cast<std::uintptr_t>(buffer.data());
        return buffer.data() + ((line_bytes - base % line_bytes) % line_bytes) / sizeof(T) + shift_floats;
    }
};

template <typename T>
void run_rows(const Program& p, const EvalOptions& options, Image& out) {
    const Box e = out.data();
    constexpr std::size_t line = line_bytes / sizeof(T);
    const std::size_t slot_floats = (std::size_t(p.span) * 4 + line - 1) / line * line;
    tbb::enumerable_thread_specific<Scratch<T>> scratch(
        [&] { return Scratch<T>{std::vector<T>(std::size_t(std::max(p.slots, 1)) * slot_floats + 2 * line)}; });
    const int rows = e.height();
    const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    const int grain = std::max(1, rows / std::max(1, threads * 16));

    tbb::parallel_for(tbb::blocked_range<int>(e.y0, e.y1, std::size_t(grain)), [&](const tbb::blocked_range<int>& r) {
        Scratch<T>& slots = scratch.local();
        SpanRun<T> run{p, out, nullptr, slot_floats};
        std::vector<Value<T>> values(p.steps.size());
        for (run.y = r.begin(); run.y != r.end(); ++run.y) {
            for (run.cx0 = e.x0; run.cx0 < e.x1; run.cx0 += p.span) {
                run.cx1 = std::min(run.cx0 + p.span, e.x1);
                run.slots = slots.at(slot_shift<T>(p, run.y, run.cx0, run.cx1));
                for (std::size_t i = 0; i < values.size(); ++i) run_step(run, i, values);
                store_root(run, values.back());
            }
        }
#if defined(__SSE2__)
        if (p.store == Store::NonTemporal) _mm_sfence();  // this task's streamed stores are visible when it ends
#endif
    });
}

}  // namespace

void evaluate_exact_pixel(const Program& p, const std::vector<const ExactValues*>& exact, int x, int y,
                          std::vector<double>& scratch, double rgba[4]) {
    // One pixel's span: a slot is one pixel, at a line of its own (run_step indexes slots
    // from cx0). Nothing writes the output row in Float64 (in_output is float only).
    constexpr std::size_t slot_doubles = line_bytes / sizeof(double);
    scratch.resize(std::size_t(std::max(p.slots, 1)) * slot_doubles);
    static Image none;
    SpanRun<double> run{p, none, scratch.data(), slot_doubles, y, x, x + 1, &exact};
    thread_local std::vector<Value<double>> values;
    values.assign(p.steps.size(), Value<double>{});
    for (std::size_t i = 0; i < values.size(); ++i) run_step(run, i, values);
    const Value<double>& root = values.back();
    for (int c = 0; c < 4; ++c) rgba[c] = root.at.empty() ? 0.0 : root.ptr[c];
}

void evaluate_exact_pixels(const Program& p, const std::vector<const ExactValues*>& exact, int y, const int* xs,
                           std::size_t count, std::vector<double>& scratch, double* rgba) {
    // Slot k holds `count` pixels; slots follow p's Float64 liveness (inputs have slots too).
    // Past them: a span of zeros (Clear, a step absent from the row) and the gathered floats.
    const std::size_t n = count * 4, slots = std::size_t(std::max(p.slots, 1));
    scratch.assign((slots + 2) * n, 0.0);
    double* const zeros = scratch.data() + slots * n;
    thread_local std::vector<float> stored;
    stored.resize(n);
    thread_local std::vector<const double*> value;
    value.assign(p.steps.size(), zeros);
    auto inside = [y](const Box& e, int x) { return y >= e.y0 && y < e.y1 && x >= e.x0 && x < e.x1; };
    for (std::size_t i = 0; i < p.steps.size(); ++i) {
        const Step& s = p.steps[i];
        if (s.slot < 0) continue;  // Clear: zero everywhere
        double* dst = scratch.data() + std::size_t(s.slot) * n;
        switch (s.kind) {
            case NodeKind::Clear:
            case NodeKind::Resample: break;  // compiled as an input (program.cpp)
            case NodeKind::Input: {
                // Outside the extent the value is zero, whose exact value is zero.
                for (std::size_t j = 0; j < count; ++j) {
                    float* q = stored.data() + 4 * j;
                    if (inside(s.extent, xs[j])) std::memcpy(q, s.image->pixel(xs[j] - s.dx, y - s.dy), 16);
                    else std::fill(q, q + 4, 0.f);
                }
                if (const ExactValues* e = exact[i]) e->exact(stored.data(), dst, count);
                else for (std::size_t k = 0; k < n; ++k) dst[k] = double(stored[k]);
                break;
            }
            case NodeKind::Unary: unary_span(s.unary, double(s.parameter), value[std::size_t(s.a)], dst, count); break;
            case NodeKind::Binary:
                // An absent operand is zero here, which each kernel turns into what run_binary
                // does for it (the operand passes alone, or the pixel is zero).
                binary_span_d(s.binary)(value[std::size_t(s.a)], value[std::size_t(s.b)], dst, count);
                break;
        }
        if (s.kind != NodeKind::Input)  // the extent rule, as run_step's presence
            for (std::size_t j = 0; j < count; ++j)
                if (!inside(s.extent, xs[j])) std::fill(dst + 4 * j, dst + 4 * j + 4, 0.0);
        value[i] = dst;
    }
    std::memcpy(rgba, p.steps.empty() ? zeros : value.back(), n * sizeof(double));
}

void execute(const Program& p, const EvalOptions& options, Image& out) {
    auto run = [&] {
        if (p.precision == Precision::Float64)
            run_rows<double>(p, options, out);
        else
            run_rows<float>(p, options, out);
    };
    // An arena of its own only when the caller's has another size: the stream loop calls
    // this once a band, and entering a new arena each time costs more than a band's
    // compositing.
    if (options.threads > 0 && options.threads != tbb::this_task_arena::max_concurrency()) {
        tbb::task_arena arena(options.threads);
        arena.execute(run);
    } else {
        run();
    }
}

}  // namespace comp::detail

// comp — Image storage.
#include "comp/image.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <sstream>

#include "comp/error.h"
#include "comp/limits.h"
#include "pages.h"

namespace comp {

Box intersect(const Box& a, const Box& b) {
    Box r{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
    return r.empty() ? Box{} : r;
}

Box hull(const Box& a, const Box& b) {
    if (a.empty()) return b.empty() ? Box{} : b;
    if (b.empty()) return a;
    return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

std::string to_string(const Box& b) {
    if (b.empty()) return "(empty)";
    std::ostringstream s;
    s << "[" << b.x0 << "," << b.x1 << ")x[" << b.y0 << "," << b.y1 << ")";
    return s.str();
}

namespace {

// The bytes of a buffer of `floats_per_pixel` over `box`, refused (LimitError) when a side
// does not fit an int, the size overflows or it is more than the memory budget: a window
// from a hostile header or two layers placed far apart must give a clear error, never a
// size that wraps round to a small buffer the kernels then write past.
std::size_t checked_buffer_bytes(const Box& box, std::size_t floats_per_pixel) {
    if (box.empty()) return 0;
    auto describe = [&] {
        return "an image of " + std::to_string(std::int64_t(box.x1) - box.x0) + " x " +
               std::to_string(std::int64_t(box.y1) - box.y0) + " pixels (data window " + to_string(box) + ")";
    };
    constexpr std::int64_t max_side = std::numeric_limits<int>::max();
    if (std::int64_t(box.x1) - box.x0 > max_side || std::int64_t(box.y1) - box.y0 > max_side)
        throw LimitError(describe() + ": a side is more than " + std::to_string(max_side) + " pixels");
    std::size_t bytes = 0;
    if (__builtin_mul_overflow(std::size_t(box.area()), floats_per_pixel * sizeof(float), &bytes))
        throw LimitError(describe() + ": its size in bytes overflows");
    if (bytes > memory_budget()) reserve_memory(bytes, describe());
    return bytes;
}

}  // namespace

void Image::FreeDeleter::operator()(float* p) const {
    if (owned) std::free(p);
}

namespace detail {

void* allocate_pages(std::size_t bytes) {
    // From 1 MiB, rounded up to whole 2 MiB pages: one fault for a band's 1.97 MB of RGBA
    // (64 rows of 1920) instead of 480, for at most 1 MiB more of address space.
    constexpr std::size_t align = 64, huge = std::size_t(2) << 20;
    const bool big = bytes >= huge / 2;
    const std::size_t a = big ? huge : align;
    bytes = (bytes + a - 1) / a * a;
    void* p = std::aligned_alloc(a, bytes);
    if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    if (big) madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return p;
}

void advise_huge_pages(void* p, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
    constexpr std::uintptr_t huge = std::uintptr_t(2) << 20;
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + huge - 1) & ~(huge - 1),
                         end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge - 1);
    if (p && end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)p, (void)bytes;
#endif
}

}  // namespace detail

// Pixels come from allocate_pages (pages.h): aligned, and huge pages when large.
Image::Buffer Image::allocate(std::size_t floats) {
    if (floats == 0) return Buffer{};
    return Buffer(static_cast<float*>(detail::allocate_pages(floats * sizeof(float))));
}

Image::Image(const Box& display, const Box& data, Init init, bool with_depth)
    : display_(display), data_(data.empty() ? Box{} : data) {
    checked_buffer_bytes(data_, channels + (with_depth ? 1 : 0));
    row_stride_ = std::ptrdiff_t(data_.width()) * channels;
    rgba_ = allocate(pixel_count() * channels);
    capacity_ = pixel_count();
    if (init == Init::Zero && rgba_) std::memset(rgba_.get(), 0, pixel_count() * channels * sizeof(float));
    if (with_depth) add_depth();
}

Image::Image(int width, int height, Init init, bool with_depth)
    : Image(Box{0, 0, width, height}, Box{0, 0, width, height}, init, with_depth) {}

Image Image::borrow(const Box& display, const Box& data, float* rgba, std::ptrdiff_t row_stride_bytes,
                    std::shared_ptr<void> owner) {
    Image im;
    im.display_ = display;
    im.data_ = data.empty() ? Box{} : data;
    checked_buffer_bytes(im.data_, channels);
    im.row_stride_ = std::ptrdiff_t(im.data_.width()) * channels;
    if (im.pixel_count() == 0) return im;
    if (!rgba || reinterpret_cast<std::uintptr_t>(rgba) % 16 != 0)
        throw Error("Image::borrow: the pixels must be 16-byte aligned");
    const std::ptrdiff_t row_bytes = std::ptrdiff_t(im.data_.width()) * 16;
    if (row_stride_bytes % 16 != 0 || (row_stride_bytes < row_bytes && -row_stride_bytes < row_bytes))
        throw Error("Image::borrow: a row stride of " + std::to_string(row_stride_bytes) +
                    " bytes for rows of " + std::to_string(row_bytes) +
                    " bytes: it must be a multiple of 16 bytes (one RGBA float pixel) and at least a row in size");
    im.row_stride_ = row_stride_bytes / std::ptrdiff_t(sizeof(float));
    im.rgba_ = Buffer(rgba, FreeDeleter{false});
    im.capacity_ = 0;  // never reused for another data window
    im.owner_ = std::move(owner);
    return im;
}

Image Image::borrow(const Box& display, const Box& data, float* rgba, std::shared_ptr<void> owner) {
    return borrow(display, data, rgba, std::ptrdiff_t(data.empty() ? 0 : data.width()) * 16, std::move(owner));
}

Image::Image(const Image& other) : display_(other.display_), data_(other.data_) {
    row_stride_ = std::ptrdiff_t(data_.width()) * channels;
    rgba_ = allocate(pixel_count() * channels);
    capacity_ = pixel_count();
    if (other.contiguous()) {
        if (rgba_) std::memcpy(rgba_.get(), other.rgba_.get(), pixel_count() * channels * sizeof(float));
    } else {
        for (int y = data_.y0; y < data_.y1; ++y)
            std::memcpy(row(y), other.row(y), std::size_t(data_.width()) * channels * sizeof(float));
    }
    if (other.depth_) {
        depth_ = allocate(pixel_count());
        std::memcpy(depth_.get(), other.depth_.get(), pixel_count() * sizeof(float));
    }
}

Image& Image::operator=(const Image& other) {
    if (this != &other) *this = Image(other);
    return *this;
}

void Image::reset_data_window(const Box& data) {
    const Box d = data.empty() ? Box{} : data;
    if (std::size_t(d.area()) > capacity_) {
        checked_buffer_bytes(d, channels + (depth_ ? 1 : 0));
        rgba_ = allocate(std::size_t(d.area()) * channels);
        owner_.reset();
        capacity_ = std::size_t(d.area());
        if (depth_) depth_ = allocate(capacity_);
    }
    data_ = d;
    row_stride_ = std::ptrdiff_t(data_.width()) * channels;
}

Pixel Image::at(int x, int y) const {
    if (!data_.contains(x, y)) return {0.f, 0.f, 0.f, 0.f};
    const float* p = pixel(x, y);
    return {p[0], p[1], p[2], p[3]};
}

void Image::set(int x, int y, const Pixel& p) { std::memcpy(pixel(x, y), p.data(), sizeof(Pixel)); }

void Image::add_depth() {
    if (depth_ || pixel_count() == 0) return;
    depth_ = allocate(std::max(capacity_, pixel_count()));
    std::fill_n(depth_.get(), pixel_count(), std::numeric_limits<float>::infinity());
}

float Image::depth_at(int x, int y) const {
    if (!depth_ || !data_.contains(x, y)) return std::numeric_limits<float>::infinity();
    return depth_row(y)[x - data_.x0];
}

}  // namespace comp

// comp — the image type: premultiplied, linear, float32 RGBA with an optional depth channel.
//
// An Image is a data window (the pixels that exist) inside a display window (the frame),
// as OpenEXR has them. Every pixel outside the data window is (0,0,0,0) by definition, so
// operators never need to touch it (see extent rules in ops.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace comp {

// A half-open integer rectangle [x0,x1) x [y0,y1). y grows downwards: row y0 is the top,
// as in OpenImageIO and OpenEXR. Half-open like OIIO's ROI, so width = x1 - x0 and an
// empty box needs no special value.
struct Box {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;

    // A side wider than an int can hold (only a hostile window has one; Image refuses it)
    // reads as INT_MAX rather than overflowing.
    constexpr int width() const { return side(x0, x1); }
    constexpr int height() const { return side(y0, y1); }
    constexpr bool empty() const { return x1 <= x0 || y1 <= y0; }
    constexpr std::int64_t area() const { return std::int64_t(width()) * height(); }
    constexpr bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
    constexpr bool contains(const Box& b) const {
        return b.empty() || (b.x0 >= x0 && b.x1 <= x1 && b.y0 >= y0 && b.y1 <= y1);
    }
    friend constexpr bool operator==(const Box&, const Box&) = default;

  private:
    static constexpr int side(int lo, int hi) {
        std::int64_t d = std::int64_t(hi) - lo;
        return d <= 0 ? 0 : d > 0x7fffffff ? 0x7fffffff : int(d);
    }
};

// The pixels in both boxes. Empty when they do not overlap.
Box intersect(const Box& a, const Box& b);
// The smallest box holding both; an empty box contributes nothing.
Box hull(const Box& a, const Box& b);
// "[x0,x1)x[y0,y1)" for messages.
std::string to_string(const Box& b);

// One premultiplied pixel: r, g, b already multiplied by a.
using Pixel = std::array<float, 4>;

// What a new Image's pixels hold. Uninitialized exists because first-touching fresh memory
// is expensive (page faults): a buffer that is about to be overwritten should not be
// zeroed first.
enum class Init { Zero, Uninitialized };

class Image {
  public:
    static constexpr int channels = 4;  // R, G, B, A interleaved

    Image() = default;  // no pixels: empty display and data windows
    Image(const Box& display, const Box& data, Init init = Init::Zero, bool with_depth = false);
    // A full-frame image of w x h at the origin.
    Image(int width, int height, Init init = Init::Zero, bool with_depth = false);
    // An image over pixels it does not own (no depth), for pipelines and bindings that already
    // hold pixels: the Python module wraps a numpy array this way instead of copying it.
    // `rgba` points at pixel (data.x0, data.y0), interleaved premultiplied float RGBA (16 bytes
    // a pixel: the kernels read pixels as they lie), 16-byte aligned. Row y + 1 starts
    // `row_stride_bytes` after row y: data.width() * 16 for contiguous rows, more for padded
    // rows or a window into a larger buffer, negative for a bottom-up buffer (OpenGL's
    // glReadPixels order); a multiple of 16 whose size is at least data.width() * 16. `owner`
    // is released once the image stops using the pixels (it is destroyed, or given a new data
    // window: reset_data_window never writes a borrowed buffer in a new layout). Writing into
    // a borrowed image (Graph::evaluate_into) writes the caller's memory. A copy owns its pixels,
    // rows contiguous. Other layouts (RGB, half, planar) are copied in, not borrowed.
    static Image borrow(const Box& display, const Box& data, float* rgba, std::ptrdiff_t row_stride_bytes,
                        std::shared_ptr<void> owner);
    // The same, rows contiguous.
    static Image borrow(const Box& display, const Box& data, float* rgba, std::shared_ptr<void> owner);

    Image(const Image& other);
    Image& operator=(const Image& other);
    Image(Image&&) noexcept = default;
    Image& operator=(Image&&) noexcept = default;
    ~Image() = default;

    const Box& display() const { return display_; }
    const Box& data() const { return data_; }
    bool empty() const { return data_.empty(); }

    // Pointer to pixel (data().x0, y). Row y + 1 starts row_stride() floats after row y:
    // data().width() * 4 except in a borrowed image.
    float* row(int y) { return rgba_.get() + row_offset(y); }
    const float* row(int y) const { return rgba_.get() + row_offset(y); }
    // Pointer to pixel (x, y), which must lie in the data window.
    float* pixel(int x, int y) { return row(y) + std::size_t(x - data_.x0) * channels; }
    const float* pixel(int x, int y) const { return row(y) + std::size_t(x - data_.x0) * channels; }
    // The pixel at (x, y), (0,0,0,0) outside the data window.
    Pixel at(int x, int y) const;
    void set(int x, int y, const Pixel& p);  // (x, y) must lie in the data window

    // Gives the image a new data window, keeping the allocation when it is large enough
    // (streaming reuses one band buffer per input). Pixel values are left unspecified.
    void reset_data_window(const Box& data);

    std::ptrdiff_t row_stride() const { return row_stride_; }
    // True when the rows follow one another with no gap, so that pixel_count() pixels lie at
    // pixels(): always so for an image that owns its pixels.
    bool contiguous() const { return row_stride_ == std::ptrdiff_t(data_.width()) * channels || data_.height() <= 1; }
    // Calls f(row pointer, pixels in the row) for each row of the data window, top to bottom:
    // the way to visit every pixel whatever the row stride.
    template <typename F>
    void for_each_row(F&& f) const {
        for (int y = data_.y0; y < data_.y1; ++y) f(row(y), std::size_t(data_.width()));
    }

    // The first row (data().y0); the whole data window only when contiguous().
    float* pixels() { return rgba_.get(); }
    const float* pixels() const { return rgba_.get(); }
    std::size_t pixel_count() const { return std::size_t(data_.area()); }

    // Depth (Z): one float per pixel of the data window, +inf where nothing was drawn.
    bool has_depth() const { return depth_ != nullptr; }
    void add_depth();  // allocates the channel, filled with +inf
    float* depth_row(int y) { return depth_.get() + std::size_t(y - data_.y0) * data_.width(); }
    const float* depth_row(int y) const {
        return depth_.get() + std::size_t(y - data_.y0) * data_.width();
    }
    // Z at (x, y); +inf outside the data window or without a depth channel.
    float depth_at(int x, int y) const;

  private:
    std::ptrdiff_t row_offset(int y) const { return std::ptrdiff_t(y - data_.y0) * row_stride_; }
    struct FreeDeleter {
        FreeDeleter() noexcept : owned(true) {}
        explicit FreeDeleter(bool owns) noexcept : owned(owns) {}
        bool owned;  // false for borrowed pixels
        void operator()(float* p) const;
    };
    using Buffer = std::unique_ptr<float[], FreeDeleter>;
    static Buffer allocate(std::size_t floats);

    Box display_{}, data_{};
    std::ptrdiff_t row_stride_ = 0;  // floats from a row to the next
    std::size_t capacity_ = 0;  // pixels allocated in rgba_; 0 for borrowed pixels
    Buffer rgba_{};
    Buffer depth_{};
    std::shared_ptr<void> owner_{};  // keeps borrowed pixels alive; null when rgba_ is owned
};

}  // namespace comp

// comp — large buffers that start fast (internal to libcomp).
//
// First-touching fresh memory costs a page fault per 4 KiB (25-33 us each on the VMs comp is
// measured on: 256 MB takes about 2 s); advised as huge pages, the same 256 MB takes about
// 50 ms. allocate_pages is the one place that decides: 64-byte aligned (a cache line, an
// AVX-512 vector), and from 2 MiB up, whole huge pages advised MADV_HUGEPAGE. Image's pixels
// and the codecs' whole-frame byte buffers both come from here.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>

namespace comp::detail {

void* allocate_pages(std::size_t bytes);  // throws std::bad_alloc; free with std::free

struct FreePages {
    void operator()(void* p) const { std::free(p); }
};

// A byte buffer from allocate_pages, uninitialised.
class PageBytes {
  public:
    PageBytes() = default;
    explicit PageBytes(std::size_t size)
        : bytes_(static_cast<unsigned char*>(size ? allocate_pages(size) : nullptr)), size_(size) {}
    unsigned char* data() { return bytes_.get(); }
    const unsigned char* data() const { return bytes_.get(); }
    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }

  private:
    std::unique_ptr<unsigned char[], FreePages> bytes_;
    std::size_t size_ = 0;
};

}  // namespace comp::detail

// comp — large buffers that start fast (internal to libcomp).
//
// First-touching fresh memory costs a page fault per 4 KiB (25-33 us each on the VMs comp is
// measured on: 256 MB takes about 2 s); advised as huge pages, the same 256 MB takes about
// 50 ms. allocate_pages is the one place that decides: 64-byte aligned (a cache line, an
// AVX-512 vector), and from 1 MiB up, whole huge pages advised MADV_HUGEPAGE. Image's pixels
// and the codecs' whole-frame byte buffers both come from here; the deep images' arrays
// (std::vectors) are advised by advise_huge_pages.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <vector>

namespace comp::detail {

void* allocate_pages(std::size_t bytes);  // throws std::bad_alloc; free with std::free

// allocate_pages as a std::allocator, for libcomp's own large arrays (a deep file's
// sample counts): whole huge pages from the first byte, where advising a std::vector's
// buffer afterwards leaves up to 2 MiB at its ends in small pages.
template <class T>
struct PageAllocator {
    using value_type = T;
    PageAllocator() = default;
    template <class U>
    PageAllocator(const PageAllocator<U>&) {}
    T* allocate(std::size_t n) { return static_cast<T*>(allocate_pages(n * sizeof(T))); }
    void deallocate(T* p, std::size_t) { std::free(p); }
    template <class U>
    bool operator==(const PageAllocator<U>&) const { return true; }
    template <class U>
    bool operator!=(const PageAllocator<U>&) const { return false; }
};
template <class T>
using PageVector = std::vector<T, PageAllocator<T>>;

// The same advice for a buffer allocate_pages did not make (a std::vector's, which the
// deep arrays are): the whole huge pages inside [p, p + bytes) are advised MADV_HUGEPAGE.
// Call it before anything touches the buffer; it changes no byte.
void advise_huge_pages(void* p, std::size_t bytes);

// v's capacity at least n, in a fresh buffer advised as huge pages when it is large; v's
// contents are dropped when it grows (for a buffer that is about to be overwritten).
template <class T>
void reserve_fresh(std::vector<T>& v, std::size_t n) {
    if (n <= v.capacity()) return;
    std::vector<T> fresh;
    fresh.reserve(n);
    advise_huge_pages(fresh.data(), n * sizeof(T));
    v.swap(fresh);
}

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

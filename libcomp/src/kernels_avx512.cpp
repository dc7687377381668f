// comp — the span kernels compiled for the avx512 instruction set (see kernels.h;
// libcomp/CMakeLists.txt sets this file's target flags).
#define COMP_KERNEL_BODY
#include "kernels.h"

const comp::detail::KernelSet& comp::detail::kernels_avx512() { return build_set(); }

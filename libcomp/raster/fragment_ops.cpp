// comp::raster — the tests of OpenGL's per-fragment stage: comparisons, stencil, depth.
#include "raster/fragment_ops.h"

namespace comp::raster {

bool compare(CompareFunc f, float value, float reference) {
    switch (f) {
        case CompareFunc::Never: return false;
        case CompareFunc::Less: return value < reference;
        case CompareFunc::Equal: return value == reference;
        case CompareFunc::Lequal: return value <= reference;
        case CompareFunc::Greater: return value > reference;
        case CompareFunc::Notequal: return value != reference;
        case CompareFunc::Gequal: return value >= reference;
        case CompareFunc::Always: return true;
    }
    return true;
}

namespace {

// glStencilOp on an 8-bit stencil buffer; only the bits of write_mask change.
std::uint8_t stencil_op(StencilOp op, std::uint8_t value, const StencilState& s) {
    int v = value;
    switch (op) {
        case StencilOp::Keep: return value;
        case StencilOp::Zero: v = 0; break;
        case StencilOp::Replace: v = s.ref & 0xff; break;
        case StencilOp::Incr: v = value == 0xff ? 0xff : value + 1; break;  // clamped
        case StencilOp::IncrWrap: v = (value + 1) & 0xff; break;
        case StencilOp::Decr: v = value == 0 ? 0 : value - 1; break;
        case StencilOp::DecrWrap: v = (value + 0xff) & 0xff; break;
        case StencilOp::Invert: v = ~value & 0xff; break;
    }
    return std::uint8_t((value & ~s.write_mask) | (v & s.write_mask));
}

}  // namespace

bool stencil_and_depth(const FragmentState& s, float z, float& depth, std::uint8_t& stencil) {
    if (s.stencil_test) {
        const StencilState& st = s.stencil;
        // glStencilFunc: the masked reference compared with the masked buffer value.
        if (!compare(st.func, float(st.ref & st.mask), float(stencil & st.mask))) {
            stencil = stencil_op(st.fail, stencil, st);
            return false;
        }
    }
    bool pass = !s.depth_test || compare(s.depth_func, z, depth);
    if (s.stencil_test) stencil = stencil_op(pass ? s.stencil.zpass : s.stencil.zfail, stencil, s.stencil);
    if (!pass) return false;
    if (s.depth_test && s.depth_write) depth = z;  // with the test disabled GL writes no depth
    return true;
}

}  // namespace comp::raster

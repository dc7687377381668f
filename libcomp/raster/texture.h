// comp::raster — textures: built (checker, image file), mipmapped, and sampled the way
// OpenGL 1.x samples them (wrap modes, nearest/linear, mipmap LOD from the screen-space
// derivatives of s,t), in linear premultiplied float so filtering never fringes at alpha edges.
#pragma once

#include "comp/image.h"
#include "raster/scene.h"

namespace comp::raster {

// A size x size texture of checks x checks squares; colours are straight RGBA (premultiplied here).
// Square (0,0) at s = t = 0 has colour a.
MipLevel make_checker(int size, int checks, Vec4 a, Vec4 b);
// A comp image (row 0 on top) as a level whose row 0 is t = 0, so the picture stands upright
// on a quad with s,t = x,y.
MipLevel image_to_level(const comp::Image& image);
// An image file as level 0 of a texture, held to limits::max_texture_side and the memory
// budget (IoError naming the file); only a regular file is read (a FIFO is refused at once).
MipLevel load_texture_level(const std::string& path);
// Level 0 followed by box-filtered halvings down to 1x1 (what gluBuild2DMipmaps makes).
std::vector<MipLevel> build_mipmaps(MipLevel base);

// Screen-space derivatives of the texture coordinates at a fragment, per pixel.
struct TexDerivs {
    float dsdx = 0, dtdx = 0, dsdy = 0, dtdy = 0;
};

// The level of detail lambda = log2(rho), rho the larger footprint of one pixel in texels.
float texture_lod(const Texture& tex, const TexDerivs& d);
// The filtered premultiplied texel at (s, t) for the fragment's derivatives.
Vec4 sample_texture(const Texture& tex, float s, float t, const TexDerivs& d);
// sample_texture() of n <= 8 fragments, the same arithmetic lane by lane: rgba[channel][j]
// for (s[j], t[j]) with derivatives deriv[0..3][j] (dsdx, dtdx, dsdy, dtdy). Every array
// holds 8 valid values (lanes from n on are computed but not returned; any values do).
void sample_texture_batch(const Texture& tex, const float* s, const float* t, const float (*deriv)[8], int n,
                          float (*rgba)[8]);

}  // namespace comp::raster

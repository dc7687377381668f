// comp::raster — the small linear algebra the rasterizer needs, in OpenGL's conventions:
// column vectors (v' = M * v), matrices built like glTranslate/glRotate/glScale/gluLookAt/
// glFrustum/glOrtho, so a transform list reads as the GL calls it replaces.
#pragma once

#include <array>
#include <cmath>

// The fragment stage's hottest functions are also compiled for AVX2 and picked when the
// program loads, where the CPU has it (a portable build otherwise targets SSE2 only). The
// build's -ffp-contract=off keeps FMA out, so each clone computes the same bits.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define COMP_RASTER_HOT __attribute__((target_clones("avx2", "default")))
#else
#define COMP_RASTER_HOT
#endif

namespace comp::raster {

struct Vec2 {
    float x = 0, y = 0;
};

struct Vec3 {
    float x = 0, y = 0, z = 0;
    constexpr Vec3() = default;
    constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
    constexpr explicit Vec3(float s) : x(s), y(s), z(s) {}
    float& operator[](int i) { return (&x)[i]; }
    float operator[](int i) const { return (&x)[i]; }
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(float s, Vec3 a) { return a * s; }
// Component-wise: a material colour times a light colour.
inline Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline Vec3& operator+=(Vec3& a, Vec3 b) { return a = a + b; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) {
    float l = length(a);
    return l > 0 ? a * (1.f / l) : a;
}

struct Vec4 {
    float x = 0, y = 0, z = 0, w = 0;
    constexpr Vec4() = default;
    constexpr Vec4(float x_, float y_, float z_, float w_) : x(x_), y(y_), z(z_), w(w_) {}
    constexpr Vec4(Vec3 v, float w_) : x(v.x), y(v.y), z(v.z), w(w_) {}
    float& operator[](int i) { return (&x)[i]; }
    float operator[](int i) const { return (&x)[i]; }
    Vec3 xyz() const { return {x, y, z}; }
};

// m[row][col]; v' = M * v.
struct Mat4 {
    std::array<std::array<float, 4>, 4> m{};

    static Mat4 identity() {
        Mat4 r;
        for (int i = 0; i < 4; ++i) r.m[i][i] = 1.f;
        return r;
    }
    Vec4 operator*(const Vec4& v) const {
        Vec4 r;
        for (int i = 0; i < 4; ++i)
            r[i] = m[i][0] * v.x + m[i][1] * v.y + m[i][2] * v.z + m[i][3] * v.w;
        return r;
    }
    Mat4 operator*(const Mat4& b) const {
        Mat4 r;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                float s = 0;
                for (int k = 0; k < 4; ++k) s += m[i][k] * b.m[k][j];
                r.m[i][j] = s;
            }
        return r;
    }
    Vec3 point(Vec3 p) const { return (*this * Vec4(p, 1.f)).xyz(); }
    // The upper 3x3 applied to a direction (no translation).
    Vec3 vector(Vec3 v) const { return (*this * Vec4(v, 0.f)).xyz(); }
};

Mat4 transpose(const Mat4& a);
// General inverse (cofactors, in double); a singular matrix gives the zero matrix.
Mat4 inverse(const Mat4& a);

Mat4 translate(Vec3 t);                          // glTranslate
Mat4 rotate(float angle_deg, Vec3 axis);         // glRotate: counter-clockwise about axis
Mat4 scale(Vec3 s);                              // glScale
Mat4 look_at(Vec3 eye, Vec3 at, Vec3 up);        // gluLookAt
Mat4 perspective(float fovy_deg, float aspect, float near, float far);  // gluPerspective
Mat4 frustum(float l, float r, float b, float t, float n, float f);      // glFrustum
Mat4 ortho(float l, float r, float b, float t, float n, float f);        // glOrtho

}  // namespace comp::raster

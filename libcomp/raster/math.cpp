// comp::raster — matrices as the OpenGL 1.x reference pages define them.
#include "raster/math.h"

#include <numbers>

namespace comp::raster {

Mat4 transpose(const Mat4& a) {
    Mat4 r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r.m[i][j] = a.m[j][i];
    return r;
}

Mat4 inverse(const Mat4& a) {
    // Gauss-Jordan with partial pivoting in double: the view and model matrices are well
    // conditioned, and double keeps eye-space reconstruction exact to float precision.
    double m[4][8];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            m[i][j] = a.m[i][j];
            m[i][j + 4] = i == j ? 1.0 : 0.0;
        }
    for (int c = 0; c < 4; ++c) {
        int p = c;
        for (int r = c + 1; r < 4; ++r)
            if (std::abs(m[r][c]) > std::abs(m[p][c])) p = r;
        if (m[p][c] == 0.0) return Mat4{};
        if (p != c)
            for (int j = 0; j < 8; ++j) std::swap(m[p][j], m[c][j]);
        double inv = 1.0 / m[c][c];
        for (int j = 0; j < 8; ++j) m[c][j] *= inv;
        for (int r = 0; r < 4; ++r) {
            if (r == c) continue;
            double f = m[r][c];
            if (f != 0.0)
                for (int j = 0; j < 8; ++j) m[r][j] -= f * m[c][j];
        }
    }
    Mat4 r;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r.m[i][j] = float(m[i][j + 4]);
    return r;
}

Mat4 translate(Vec3 t) {
    Mat4 r = Mat4::identity();
    r.m[0][3] = t.x;
    r.m[1][3] = t.y;
    r.m[2][3] = t.z;
    return r;
}

Mat4 rotate(float angle_deg, Vec3 axis) {
    Vec3 u = normalize(axis);
    double a = double(angle_deg) * std::numbers::pi / 180.0;
    double c = std::cos(a), s = std::sin(a), t = 1.0 - c;
    double x = u.x, y = u.y, z = u.z;
    Mat4 r = Mat4::identity();
    r.m[0][0] = float(x * x * t + c);
    r.m[0][1] = float(x * y * t - z * s);
    r.m[0][2] = float(x * z * t + y * s);
    r.m[1][0] = float(y * x * t + z * s);
    r.m[1][1] = float(y * y * t + c);
    r.m[1][2] = float(y * z * t - x * s);
    r.m[2][0] = float(x * z * t - y * s);
    r.m[2][1] = float(y * z * t + x * s);
    r.m[2][2] = float(z * z * t + c);
    return r;
}

Mat4 scale(Vec3 s) {
    Mat4 r = Mat4::identity();
    r.m[0][0] = s.x;
    r.m[1][1] = s.y;
    r.m[2][2] = s.z;
    return r;
}

Mat4 look_at(Vec3 eye, Vec3 at, Vec3 up) {
    // The eye looks down its -Z; rows are the camera's right, up and backward axes.
    Vec3 f = normalize(at - eye);
    Vec3 s = normalize(cross(f, up));
    Vec3 u = cross(s, f);
    Mat4 r = Mat4::identity();
    for (int j = 0; j < 3; ++j) {
        r.m[0][j] = s[j];
        r.m[1][j] = u[j];
        r.m[2][j] = -f[j];
    }
    return r * translate(-eye);
}

Mat4 frustum(float l, float r, float b, float t, float n, float f) {
    Mat4 m;
    m.m[0][0] = 2 * n / (r - l);
    m.m[0][2] = (r + l) / (r - l);
    m.m[1][1] = 2 * n / (t - b);
    m.m[1][2] = (t + b) / (t - b);
    m.m[2][2] = -(f + n) / (f - n);
    m.m[2][3] = -2 * f * n / (f - n);
    m.m[3][2] = -1;
    return m;
}

Mat4 perspective(float fovy_deg, float aspect, float n, float f) {
    float t = n * float(std::tan(double(fovy_deg) * std::numbers::pi / 360.0));
    return frustum(-t * aspect, t * aspect, -t, t, n, f);
}

Mat4 ortho(float l, float r, float b, float t, float n, float f) {
    Mat4 m = Mat4::identity();
    m.m[0][0] = 2 / (r - l);
    m.m[0][3] = -(r + l) / (r - l);
    m.m[1][1] = 2 / (t - b);
    m.m[1][3] = -(t + b) / (t - b);
    m.m[2][2] = -2 / (f - n);
    m.m[2][3] = -(f + n) / (f - n);
    return m;
}

}  // namespace comp::raster

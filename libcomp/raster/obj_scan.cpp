// comp::raster — the OBJ pre-scan (raster/obj_scan.h). It reads lines and face corners the
// way tinyobjloader 2.0 does (its safeGetline, parseTriple and atoi), so that it checks
// exactly the indices tinyobjloader will use.
#include "raster/obj_scan.h"

#include <algorithm>
#include <climits>
#include <cstring>

#include "comp/error.h"

namespace comp::raster {

namespace {

bool blank(char c) { return c == ' ' || c == '\t'; }
bool c_space(char c) { return blank(c) || c == '\n' || c == '\v' || c == '\f' || c == '\r'; }  // isspace in "C"

class Scanner {
  public:
    Scanner(std::string& text, const std::string& path) : text_(text), path_(path) {}

    ObjCounts run() {
        char* p = text_.data();
        char* const end = p + text_.size();
        while (p < end) {
            char* e = p;
            while (e < end && *e != '\n' && *e != '\r') ++e;
            char* next = e;
            if (next < end) next += (*next == '\r' && next + 1 < end && next[1] == '\n') ? 2 : 1;
            ++line_;
            // tinyobjloader reads a line as a C string: a NUL byte ends it.
            if (char* nul = static_cast<char*>(std::memchr(p, '\0', std::size_t(e - p)))) e = nul;
            scan_line(p, e);
            p = next;
        }
        if (counts_.positions > INT_MAX || counts_.normals > INT_MAX || counts_.texcoords > INT_MAX)
            throw IoError(path_, "more than " + std::to_string(INT_MAX) + " vertices, normals or texture coordinates");
        return counts_;
    }

  private:
    [[noreturn]] void fail(const std::string& problem) const {
        throw IoError(path_, "line " + std::to_string(line_) + ": " + problem);
    }

    void scan_line(char* p, const char* e) {
        while (p < e && blank(*p)) ++p;
        auto is = [&](const char* word) {
            std::size_t n = std::strlen(word);
            return std::size_t(e - p) > n && std::memcmp(p, word, n) == 0 && blank(p[n]);
        };
        if (is("v")) ++counts_.positions, check_exponents(p + 2, e, 6);
        else if (is("vn")) ++counts_.normals, check_exponents(p + 3, e, 3);
        else if (is("vt")) ++counts_.texcoords, check_exponents(p + 3, e, 2);
        else if (is("f")) face(p + 2, e);
        else if (is("t") || is("vw")) *p = '#';  // unused by comp; see the header
    }

    // tinyobjloader's tryParseDouble overflows an int on an exponent of ten digits; such a
    // number is infinite or zero anyway. Only the first `n` numbers are parsed.
    void check_exponents(const char* p, const char* e, int n) {
        for (int k = 0; k < n && p < e; ++k) {
            while (p < e && blank(*p)) ++p;
            const char* t = p;
            while (p < e && !blank(*p)) ++p;
            const char* x = t;
            while (x < p && *x != 'e' && *x != 'E') ++x;
            if (x == p) continue;
            ++x;
            if (x < p && (*x == '+' || *x == '-')) ++x;
            long long exponent = 0;
            for (; x < p && *x >= '0' && *x <= '9'; ++x) exponent = std::min(exponent * 10 + (*x - '0'), 10000000000LL);
            if (exponent >= 1000000000LL) fail("the number '" + std::string(t, p) + "' is out of range");
        }
    }

    // atoi at p, as tinyobjloader calls it (saturated far beyond any count); then p moves
    // on as tinyobjloader's parser does: from where atoi started, to the next '/' or blank.
    long long index(const char*& p, const char* e) const {
        const char* q = p;
        while (q < e && c_space(*q)) ++q;
        bool negative = q < e && *q == '-';
        if (q < e && (*q == '+' || *q == '-')) ++q;
        constexpr long long cap = 1000000000000000000LL;
        long long v = 0;
        for (; q < e && *q >= '0' && *q <= '9'; ++q) v = v <= cap / 10 ? v * 10 + (*q - '0') : cap;
        while (p < e && *p != '/' && !blank(*p) && *p != '\r') ++p;
        return negative ? -v : v;
    }

    void check(long long index, std::size_t count, const char* kind, int corner) const {
        std::string where = "face corner " + std::to_string(corner) + ": " + kind + " index ";
        if (index == 0) fail(where + "0 or missing (OBJ counts from 1)");
        long long resolved = index > 0 ? index - 1 : (long long)count + index;
        if (resolved < 0 || resolved >= (long long)count)
            fail(where + std::to_string(index) + " is out of range (" + std::to_string(count) + " " + kind +
                 (count == 1 ? "" : "s") + " so far)");
    }

    // One face: corners v, v/vt, v//vn or v/vt/vn until the end of the line.
    void face(const char* p, const char* e) {
        while (p < e && blank(*p)) ++p;
        int corners = 0;
        while (p < e && *p != '\r') {
            ++corners;
            check(index(p, e), counts_.positions, "position", corners);
            if (p < e && *p == '/') {
                ++p;
                if (p < e && *p == '/') {
                    ++p;
                    check(index(p, e), counts_.normals, "normal", corners);
                } else {
                    check(index(p, e), counts_.texcoords, "texture coordinate", corners);
                    if (p < e && *p == '/') {
                        ++p;
                        check(index(p, e), counts_.normals, "normal", corners);
                    }
                }
            }
            while (p < e && (blank(*p) || *p == '\r')) ++p;
        }
        counts_.corners += std::size_t(corners);
        if (corners >= 3) counts_.triangles += std::size_t(corners - 2);
    }

    std::string& text_;
    const std::string& path_;
    std::size_t line_ = 0;
    ObjCounts counts_;
};

}  // namespace

ObjCounts scan_obj(std::string& text, const std::string& path) { return Scanner(text, path).run(); }

}  // namespace comp::raster

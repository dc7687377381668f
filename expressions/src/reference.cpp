// comp::expr — operator reference text, generated from the table in ops.h.
#include "comp/expr/reference.h"

#include <sstream>

#include "comp/expr/ast.h"
#include "comp/ops.h"
#include "functions.h"

namespace comp::expr {

namespace {

std::string factor_text(Factor f, const char* other) {
    switch (f) {
        case Factor::Zero: return "0";
        case Factor::One: return "1";
        case Factor::OtherAlpha: return std::string("a") + other;
        case Factor::OneMinusOtherAlpha: return std::string("1-a") + other;
    }
    return "?";
}

// The extent rule of ops.h, as the reference prints it.
std::string extent_text(const BinaryOpInfo& row) { return std::string(to_string(extent_rule(row.op))); }

std::string spellings(const BinaryOpInfo& row) {
    std::string out;
    for (const auto& w : infix_keywords())
        if (infix_keyword(w) == row.op) out += (out.empty() ? "" : ", ") + std::string("A ") + w + " B";
    return out;
}

}  // namespace

std::string language_summary() {
    return "A script is statements, one a line or separated by ';': NAME = expression, or a bare\n"
           "expression. The last statement is the result; '#' starts a comment. Images come from\n"
           "NAME=FILE bindings, load(\"file.exr\"), render(\"scene.json\", pass=\"color\") and earlier\n"
           "statements. All compositing operators share one precedence and associate to the left;\n"
           "parentheses group. Numbers (+ - * /, `frame` with --frames) parameterize darken, dissolve,\n"
           "opaque, translate, crop and reformat. Example:\n\n"
           "    comp -e 'Image2 = (FFire plus (BFire out Planet)) over darken(Planet, .8) over Stars' \\\n"
           "         FFire=ffire.exr BFire=bfire.exr Planet=planet.exr Stars=stars.exr -o image2.exr\n";
}

std::string operator_reference(bool markdown) {
    std::ostringstream s;
    if (markdown) {
        s << "| function | infix | Porter & Duff | Fa | Fb | result | extent |\n";
        s << "|---|---|---|---|---|---|---|\n";
        for (const auto& row : binary_ops()) {
            std::string infix = spellings(row);
            s << "| `" << row.name << "(A, B)` | " << (infix.empty() ? "—" : "`" + infix + "`") << " | " << row.paper
              << " | " << factor_text(row.fa, "B") << " | " << factor_text(row.fb, "A") << " | " << row.formula
              << " | " << extent_text(row) << " |\n";
        }
        s << "\n| function | parameter range | result | extent |\n|---|---|---|---|\n";
        for (const auto& row : unary_ops())
            s << "| `" << row.name << "(X, " << row.parameter << ")` | " << row.parameter << " " << detail::range_text(row.op)
              << " | " << row.formula << " | X |\n";
        return s.str();
    }
    s << "Binary operators (O = Fa*A + Fb*B; aA, aB: the operands' alphas):\n";
    for (const auto& row : binary_ops()) {
        std::string call = std::string(row.name) + "(A, B)";
        std::string infix = spellings(row);
        s << "  " << call << std::string(call.size() < 16 ? 16 - call.size() : 1, ' ') << row.formula;
        std::string formula(row.formula);
        s << std::string(formula.size() < 22 ? 22 - formula.size() : 1, ' ') << "extent " << extent_text(row);
        if (!infix.empty()) s << "; infix: " << infix;
        s << "\n";
    }
    s << "Unary operators:\n";
    for (const auto& row : unary_ops()) {
        std::string call = std::string(row.name) + "(X, " + std::string(row.parameter) + ")";
        std::string formula(row.formula);
        s << "  " << call << std::string(call.size() < 20 ? 20 - call.size() : 1, ' ') << formula
          << std::string(formula.size() < 44 ? 44 - formula.size() : 1, ' ') << row.parameter << " "
          << detail::range_text(row.op) << "\n";
    }
    s << placement_reference() << depth_reference();
    return s.str();
}

std::string placement_reference() {
    return "Placement and framing (whole pixels; a box is [x0,x1)x[y0,y1), y down from the top):\n"
           "  translate(X, dx, dy)      moves X's data, keeps its frame (oiiotool --paste, --origin)\n"
           "  crop(X, x0, y0, x1, y1)   keeps X inside the box, and its frame (oiiotool --crop)\n"
           "  reformat(X, w, h)         scales X's frame onto [0,w)x[0,h): filter=\"lanczos3\" (default) or\n"
           "                            \"mitchell\"; resize=\"none\" sets the frame only (oiiotool --resize)\n"
           "Operands whose frames differ composite in B's frame (Nuke's Merge); the data is the\n"
           "extent rule's (for over, the union of both).\n";
}

std::string depth_reference() {
    return "Depth and deep images (docs/deep.md):\n"
           "  zover(A, B)               per pixel the nearer of A and B over the farther, by their Z (Nuke's\n"
           "                            ZMerge, oiiotool --zover); A and B keep Z: load(), bound inputs,\n"
           "                            render(pass=\"depth\"), flatten(), zover()\n"
           "  A over B, A out B         of deep images: deep merge, deep holdout (--deepmerge, --deepholdout)\n"
           "  flatten(D)                a deep image composited front to back: a flat image with Z (--flatten)\n"
           "  deepen(X), deepen(X, z)   a flat image as one sample a pixel, at its Z or at z (--deepen)\n"
           "  tidy(D)                   sorted, overlaps split, coincident samples merged\n"
           "Deep images come from deep EXRs (load() or NAME=FILE) and render(..., pass=\"deep\"); mixing\n"
           "deep and flat operands is error E206. A deep result is written as a deep EXR.\n";
}

}  // namespace comp::expr

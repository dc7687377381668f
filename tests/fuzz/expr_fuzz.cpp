// libFuzzer target for the expression language: any bytes must compile to a Script or to
// diagnostics, format without trouble, and, when valid, fold and evaluate on tiny images.
// No crash, no hang, no sanitizer report. Seeds: tests/data/scripts/{good,bad}.
#include <cstddef>
#include <cstdint>
#include <string>

#include "comp/expr/script.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace expr = comp::expr;
    std::string text(reinterpret_cast<const char*>(data), size);
    expr::CompileOptions options;
    options.inputs = {"A", "B", "C"};
    options.frames = true;
    expr::Script script = expr::compile(text, "fuzz.comp", options);
    (void)script.format_diagnostics();
    for (const auto& s : script.ast.statements) (void)expr::to_string(script.ast, s);
    if (!script.ok()) return 0;
    try {
        expr::Evaluator evaluator(script);
        evaluator.check_frame(1);
        // Evaluate only what needs no files: load() and render() paths come from the input.
        if (!evaluator.files(1).empty()) return 0;
        comp::Image a(comp::Box{0, 0, 4, 3}, comp::Box{0, 0, 3, 3});
        comp::Image b(comp::Box{0, 0, 4, 3}, comp::Box{1, 1, 4, 3});
        comp::Image c(comp::Box{0, 0, 4, 3}, comp::Box{0, 0, 0, 0});
        a.set(1, 1, {0.5f, 0.25f, 0.f, 0.5f});
        b.set(2, 2, {0.f, 0.f, 1.f, 1.f});
        (void)evaluator.run({{"A", &a}, {"B", &b}, {"C", &c}}, 1);
    } catch (const comp::expr::ScriptError&) {
        // a per-frame parameter out of range: a proper diagnostic
    }
    return 0;
}

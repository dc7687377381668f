// script: runs a comp script from C++ with the expression library (comp::expressions).
//
//     script 'TEXT' OUT NAME=FILE ...        e.g.  script 'Logo over Plate' out.exr Logo=logo.png Plate=plate.exr
//
// comp::expr::compile checks the whole script and returns every diagnostic (nothing is
// thrown for a bad script); comp::expr::evaluate lowers it to one fused Graph and runs it.
// The Inputs map holds pointers: the images must outlive the evaluation.
#include <iostream>
#include <map>
#include <string>

#include <comp/error.h>
#include <comp/expr/script.h>
#include <comp/io.h>
#include <comp/version.h>

int main(int argc, char** argv) {
    if (argc < 3) {
        std::cerr << "usage: " << argv[0] << " 'TEXT' OUT [NAME=FILE ...]   (comp " << comp::version() << ")\n";
        return 2;
    }
    comp::expr::CompileOptions options;
    std::map<std::string, comp::Image> images;  // alive until the end: Inputs point at them
    comp::expr::Inputs inputs;
    try {
        for (int i = 3; i < argc; ++i) {
            const std::string binding = argv[i];
            const auto eq = binding.find('=');
            if (eq == std::string::npos) {
                std::cerr << argv[0] << ": expected NAME=FILE, got '" << binding << "'\n";
                return 2;
            }
            const std::string name = binding.substr(0, eq);
            options.inputs.push_back(name);
            inputs[name] = &(images[name] = comp::read(binding.substr(eq + 1)));
        }
        const comp::expr::Script script = comp::expr::compile(argv[1], "script", options);
        std::cerr << script.format_diagnostics();  // warnings too
        if (!script.ok()) return 2;
        comp::write(comp::expr::evaluate(script, inputs), argv[2]);
    } catch (const comp::Error& e) {
        std::cerr << argv[0] << ": " << e.what() << '\n';
        return 1;
    }
    return 0;
}

// comp — what an output loses, said once (WriteReport, comp/io.h), and the inputs an
// output's defaults follow (follow_inputs).
#include <string>

#include "comp/error.h"
#include "comp/io.h"
#include "output_plan.h"

namespace comp {

std::string WriteReport::losses() const {
    std::string out;
    auto add = [&](const std::string& what) { out += (out.empty() ? "" : "; ") + what; };
    if (clamped > 0)
        add(std::to_string(clamped) + " values outside [0, 1] clamped by the " + data_type +
            " format (EXR, or --data-type half/float, keeps them)");
    if (half_overflow > 0)
        add(std::to_string(half_overflow) + " values beyond half's range (65504) written as +-inf (--data-type float keeps them)");
    if (!type_note.empty()) add(type_note);
    return out;
}

void follow_inputs(WriteOptions& options, const std::vector<ReadReport>& inputs) {
    static const char* const widening[] = {"uint8", "uint16", "half", "float"};
    int widest = -1;
    options.inputs_grey = !inputs.empty();
    options.inputs_alpha = inputs.empty();
    for (const ReadReport& r : inputs) {
        for (int k = 0; k < 4; ++k)
            if (r.data_type == widening[k] && k > widest) widest = k;
        options.inputs_grey = options.inputs_grey && r.colour_channels == 1;
        options.inputs_alpha = options.inputs_alpha || r.had_alpha;
        options.dither = options.dither || r.dither;
    }
    options.input_data_type = widest < 0 ? std::string() : widening[widest];
}

namespace detail {

void refuse_losses(const OutputPlan& plan, const WriteReport& report) {
    if (!plan.strict || (report.clamped == 0 && report.half_overflow == 0)) return;
    throw IoError(plan.path, "not written (--strict): " + report.losses());
}

}  // namespace detail
}  // namespace comp

// The shape of every result JSON the report draws, checked whole before any drawing, so
// that the drawing code can read what it needs without checking (issue 24: short arrays
// read past their end, NaN and inf written into the page).
#pragma once

#include <nlohmann/json.hpp>

namespace flexvi::report_internal {

// Throws flexvi::Error with one line naming the first field that does not fit its report
// kind's schema ("views_used[0].corners[3] must be 4 numbers"): a missing field the
// report needs, a value of the wrong type, an array of the wrong length, a number that is
// not finite (anywhere in the result, also in fields the report does not read), an
// integer out of range, nesting deeper than 64 levels, or an unknown report_kind. Every
// field the page prints is checked for its type and a range a calibration can have:
// counts and indices integers (a movement's poses among the poses given), RMS, std devs
// and variances non-negative, std devs a number or a status flexvi writes, transforms
// rigid with the row 0 0 0 1, camera matrices as the camera files' reader takes them,
// lengths under 1e9, pixel quantities under 1e7, angles under 360 degrees.
void ValidateResult(const nlohmann::json& result);

}  // namespace flexvi::report_internal

#pragma once
// The files `softlab stretch` writes: curve.csv (time_s,length_m,elongation_m,
// one row per step, metres and seconds) and summary.json ("format":
// "softlab.stretch-summary/1": the inputs echoed and the summary, SI units,
// null where a value does not apply). Schemas: docs/formats.md.

#include <string>

#include "softlab/sim/stretch.h"

namespace softlab {

/// curve.csv text for a result.
std::string StretchCurveCsv(const StretchResult& result);

/// summary.json text for the options and result.
std::string StretchSummaryJson(const StretchOptions& options, const StretchResult& result);

}  // namespace softlab

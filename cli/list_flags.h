#pragma once
// Comma-separated flag values ("30kPa,69kPa", "3,6,9", "0.5x5x20cm,0.5x10x20cm").

#include <string>
#include <vector>

#include "softlab/core/units.h"

namespace softlab {

/// Splits on ','; empty items are an InputError naming the flag.
std::vector<std::string> SplitList(const std::string& text, const std::string& flag);
std::vector<double> ParseQuantityList(const std::string& text, Dimension dimension,
                                      const std::string& flag);
std::vector<int> ParseIntList(const std::string& text, const std::string& flag);
std::vector<SpecimenSize> ParseSpecimenList(const std::string& text, const std::string& flag);

/// "low:high" (two quantities) or "start:stop:step" (the values from start
/// to stop inclusive, within a rounding of step/1000), each with units of
/// `dimension`. InputError naming the flag for any other shape.
std::vector<double> ParseColonRange(const std::string& text, Dimension dimension, const std::string& flag);

}  // namespace softlab

#include "list_flags.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "softlab/core/error.h"

namespace softlab {

std::vector<std::string> SplitList(const std::string& text, const std::string& flag) {
  std::vector<std::string> items;
  std::string item;
  std::stringstream stream(text);
  while (std::getline(stream, item, ',')) {
    if (item.empty()) throw InputError(flag + ": empty item in list '" + text + "'");
    items.push_back(item);
  }
  if (items.empty() || text.back() == ',') {
    throw InputError(flag + ": empty item in list '" + text + "'");
  }
  return items;
}

std::vector<double> ParseQuantityList(const std::string& text, Dimension dimension,
                                      const std::string& flag) {
  std::vector<double> values;
  for (const std::string& item : SplitList(text, flag)) {
    values.push_back(ParseQuantity(item, dimension, flag));
  }
  return values;
}

std::vector<int> ParseIntList(const std::string& text, const std::string& flag) {
  std::vector<int> values;
  for (const std::string& item : SplitList(text, flag)) {
    char* end = nullptr;
    const long value = std::strtol(item.c_str(), &end, 10);
    if (end == item.c_str() || *end != '\0') {
      throw InputError(flag + ": '" + item + "' is not a whole number");
    }
    values.push_back(static_cast<int>(value));
  }
  return values;
}

std::vector<SpecimenSize> ParseSpecimenList(const std::string& text, const std::string& flag) {
  std::vector<SpecimenSize> specimens;
  for (const std::string& item : SplitList(text, flag)) {
    specimens.push_back(ParseSpecimen(item, flag));
  }
  return specimens;
}

std::vector<double> ParseColonRange(const std::string& text, Dimension dimension, const std::string& flag) {
  std::vector<double> parts;
  std::string item;
  std::stringstream stream(text);
  while (std::getline(stream, item, ':')) parts.push_back(ParseQuantity(item, dimension, flag));
  if (parts.size() == 2 && !text.empty() && text.back() != ':') return parts;
  if (parts.size() != 3 || !(parts[2] > 0) || !(parts[1] >= parts[0])) {
    throw InputError(flag + ": '" + text + "' is not low:high or start:stop:step with step > 0 and stop >= start");
  }
  std::vector<double> values;
  const long count = std::lround(std::floor((parts[1] - parts[0]) / parts[2] + 1e-3)) + 1;
  if (count > 100000) throw InputError(flag + ": '" + text + "' asks for " + std::to_string(count) + " values");
  for (long i = 0; i < count; ++i) values.push_back(parts[0] + i * parts[2]);
  return values;
}

}  // namespace softlab

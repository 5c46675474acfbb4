#include "softlab/core/json.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "softlab/core/error.h"

namespace softlab {

namespace {

// "origin:line: <what> at column C: detail" for the byte at `offset`.
[[noreturn]] void FailAt(const std::string& text, const std::string& origin, size_t offset, const std::string& what,
                         const std::string& detail) {
  offset = std::min(offset, text.size());
  int line = 1;
  size_t line_start = 0;
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  throw InputError(Located(origin, line, what + " at column " + std::to_string(offset - line_start + 1) + ": " + detail));
}

}  // namespace

Json ParseJsonText(const std::string& text, const std::string& origin) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const size_t colon = what.rfind(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    FailAt(text, origin, e.byte > 0 ? e.byte - 1 : 0, "JSON syntax error", what);
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond double range ("1e999"): nlohmann names the number, not where it is.
    const std::string what = e.what();
    const size_t open = what.find('\''), close = what.rfind('\'');
    const std::string number = open != std::string::npos && close > open ? what.substr(open + 1, close - open - 1) : "";
    const size_t offset = number.empty() ? std::string::npos : text.find(number);
    FailAt(text, origin, offset == std::string::npos ? 0 : offset, "JSON number out of range",
           number.empty() ? what : "'" + number + "'");
  }
}

JsonField::JsonField(const Json& json, std::string origin, std::string pointer)
    : json_(json), origin_(std::move(origin)), pointer_(std::move(pointer)) {}

void JsonField::Fail(const std::string& what) const {
  throw InputError(origin_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": " + what);
}

bool JsonField::Has(const std::string& key) const {
  return json_.is_object() && json_.contains(key) && !json_[key].is_null();
}

JsonField JsonField::operator[](const std::string& key) const {
  if (!json_.is_object()) Fail("must be an object");
  if (!Has(key)) Fail("missing field '" + key + "'");
  return JsonField(json_[key], origin_, pointer_ + "/" + key);
}

size_t JsonField::size() const {
  if (!json_.is_array()) Fail("must be an array");
  return json_.size();
}

JsonField JsonField::At(size_t index) const {
  if (index >= size()) Fail("has no element " + std::to_string(index));
  return JsonField(json_[index], origin_, pointer_ + "/" + std::to_string(index));
}

double JsonField::Number() const {
  if (!json_.is_number()) Fail("must be a number, not " + json_.dump());
  const double value = json_.get<double>();
  if (!std::isfinite(value)) Fail("must be finite");
  return value;
}

double JsonField::PositiveNumber() const {
  const double value = Number();
  if (!(value > 0)) Fail("must be positive, not " + json_.dump());
  return value;
}

double JsonField::NonNegativeNumber() const {
  const double value = Number();
  if (value < 0) Fail("must not be negative, not " + json_.dump());
  return value;
}

double JsonField::NumberOr(const std::string& key, double fallback) const {
  return Has(key) ? (*this)[key].Number() : fallback;
}

int JsonField::Integer() const {
  const double value = Number();
  if (value != std::floor(value) || std::fabs(value) > std::numeric_limits<int>::max()) {
    Fail("must be a whole number, not " + json_.dump());
  }
  return static_cast<int>(value);
}

long JsonField::Count() const {
  const double value = Number();
  if (value != std::floor(value) || value < 0 || value > 9007199254740992.0) {
    Fail("must be a whole number of at least 0, not " + json_.dump());
  }
  return static_cast<long>(value);
}

std::string JsonField::String() const {
  if (!json_.is_string()) Fail("must be a string, not " + json_.dump());
  return json_.get<std::string>();
}

std::string JsonField::StringOr(const std::string& key, const std::string& fallback) const {
  return Has(key) ? (*this)[key].String() : fallback;
}

bool JsonField::Bool() const {
  if (!json_.is_boolean()) Fail("must be true or false, not " + json_.dump());
  return json_.get<bool>();
}

bool JsonField::BoolOr(const std::string& key, bool fallback) const {
  return Has(key) ? (*this)[key].Bool() : fallback;
}

std::vector<double> JsonField::Numbers(size_t count) const {
  if (size() != count) Fail("must be an array of " + std::to_string(count) + " numbers, not " + json_.dump());
  std::vector<double> values;
  for (size_t i = 0; i < count; ++i) values.push_back(At(i).Number());
  return values;
}

void RequireFormat(const JsonField& root, const std::string& format, const std::string& kind) {
  if (!root.json().is_object() || !root.Has("format") || !root.json()["format"].is_string() ||
      root.json()["format"].get<std::string>() != format) {
    root.Fail("not a softlab " + kind + " file (\"format\" must be \"" + format + "\")");
  }
}

}  // namespace softlab

#pragma once
// Reading the JSON files softlab exchanges (robot, genome, checkpoint) with
// errors a user can act on: every failure names the file, the JSON pointer of
// the field ("/segments/2/size_m") and what is wrong; syntax errors name the
// line and column.

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace softlab {

using Json = nlohmann::ordered_json;

/// `value` as a JSON number, or null where it is not finite (NaN: not
/// known; JSON has no NaN or infinity).
inline Json JsonNumberOrNull(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

/// Parses JSON text; InputError "origin:line: JSON syntax error at column C: ..." otherwise.
Json ParseJsonText(const std::string& text, const std::string& origin);

/// A JSON value with where it came from, for checked access.
class JsonField {
 public:
  JsonField(const Json& json, std::string origin, std::string pointer = "");

  bool Has(const std::string& key) const;  // present and not null
  JsonField operator[](const std::string& key) const;  // required member
  JsonField At(size_t index) const;
  size_t size() const;  // elements of an array (InputError unless an array)

  double Number() const;                       // finite number
  double PositiveNumber() const;               // finite and > 0
  double NonNegativeNumber() const;            // finite and >= 0
  double NumberOr(const std::string& key, double fallback) const;
  int Integer() const;                         // a whole number in int range
  long Count() const;                          // a whole number in [0, 2^53]
  std::string String() const;
  std::string StringOr(const std::string& key, const std::string& fallback) const;
  bool Bool() const;
  bool BoolOr(const std::string& key, bool fallback) const;
  std::vector<double> Numbers(size_t count) const;  // an array of exactly `count` finite numbers
  const Json& json() const { return json_; }

  /// Throws InputError "origin: pointer: what".
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  const Json& json_;
  std::string origin_;
  std::string pointer_;
};

/// Checks json["format"] == format; InputError naming the file otherwise.
void RequireFormat(const JsonField& root, const std::string& format, const std::string& kind);

}  // namespace softlab

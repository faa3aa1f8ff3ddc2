#include "lcgi/app/validators.h"

#include <cmath>
#include <sstream>

#include "lcgi/util/error.h"

namespace lcgi::app {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// The value as a number, or NaN when it is none (CLI11 then reports the conversion itself).
double Parse(const std::string& text) {
  double v = NAN;
  if (!CLI::detail::lexical_cast(text, v)) return NAN;
  return v;
}

}  // namespace

CLI::Validator FiniteRange(double lo, double hi, const std::string& unit) {
  const std::string range = "[" + Num(lo) + ", " + Num(hi) + "]" + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const double v = Parse(text);
        if (std::isfinite(v) && v >= lo && v <= hi) return {};
        return "Value " + text + " not in " + range;
      },
      "FLOAT in " + range);
}

CLI::Validator Unsigned() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (!text.empty() && text.find_first_not_of("0123456789") == std::string::npos) return {};
        return "Value " + text + " is not a whole number >= 0";
      },
      "UINT");
}

CLI::Validator FinitePositive(const std::string& unit) {
  const std::string what = "a finite number > 0" + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [what](std::string& text) -> std::string {
        const double v = Parse(text);
        if (std::isfinite(v) && v > 0) return {};
        return "Value " + text + " is not " + what;
      },
      "POSITIVE");
}

CLI::Validator NonEmpty() {
  return CLI::Validator(
      [](std::string& text) -> std::string { return text.empty() ? "must not be empty" : ""; }, "");
}

std::vector<std::string> SplitList(const std::string& text, const std::string& option) {
  if (text.empty()) throw Error(option + ": empty list");
  std::vector<std::string> items;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    items.push_back(text.substr(start, comma == std::string::npos ? comma : comma - start));
    if (items.back().empty()) throw Error(option + ": an empty entry in '" + text + "'");
    if (comma == std::string::npos) return items;
    start = comma + 1;
  }
}

}  // namespace lcgi::app

#include "lcgi/app/validators.h"

#include <cmath>
#include <sstream>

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

}  // namespace lcgi::app

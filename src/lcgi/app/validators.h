// Option checks for CLI11 that refuse NaN: CLI::Range and CLI::PositiveNumber compare with <
// and >, which are false for NaN, so "--fov nan" passed them.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace lcgi::app {

/// A finite number in [lo, hi] ("Value nan not in [1, 179]" otherwise).
[[nodiscard]] CLI::Validator FiniteRange(double lo, double hi, const std::string& unit = "");

/// A finite number > 0.
[[nodiscard]] CLI::Validator FinitePositive(const std::string& unit = "");

}  // namespace lcgi::app

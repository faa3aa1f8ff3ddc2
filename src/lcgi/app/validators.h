// Checks of option values: CLI11 validators that refuse NaN (CLI::Range and
// CLI::PositiveNumber compare with < and >, which are false for NaN, so "--fov nan" passed
// them) and empty values, and the split of comma-separated lists.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace lcgi::app {

/// A finite number in [lo, hi] ("Value nan not in [1, 179]" otherwise).
[[nodiscard]] CLI::Validator FiniteRange(double lo, double hi, const std::string& unit = "");

/// A finite number > 0.
[[nodiscard]] CLI::Validator FinitePositive(const std::string& unit = "");

/// A whole number >= 0 written without a sign (CLI11 reads "-1" into an unsigned option as
/// 2^64 - 1, and 2^32 + 1 into a 32-bit one as 1).
[[nodiscard]] CLI::Validator Unsigned();

/// A value that is not the empty string (an option whose empty value would read as not given).
[[nodiscard]] CLI::Validator NonEmpty();

/// The entries of a comma-separated option value; Error naming the option for an empty value
/// or an empty entry ("60,", "a,,b": std::getline would drop a trailing one unseen).
[[nodiscard]] std::vector<std::string> SplitList(const std::string& text,
                                                 const std::string& option);

}  // namespace lcgi::app

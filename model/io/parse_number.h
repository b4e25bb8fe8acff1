#pragma once
// Strict number parsing for everything a person types (files and flags): the whole text must be a
// finite number ("12", "-0.5", "1e-3"); "12mm", "", "nan" are not.
#include <optional>
#include <string>

namespace avs::io {
std::optional<double> ParseDouble(const std::string& text);
std::optional<long> ParseInteger(const std::string& text);
}  // namespace avs::io

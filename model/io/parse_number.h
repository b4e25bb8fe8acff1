#pragma once
// The one strict number parser for everything a person types (files and flags) and the one number
// format for everything avs writes.
//
// Parsing: the whole text must be a finite decimal number ("12", "-0.5", "+3", "1e-3", ".5",
// subnormals such as "4.9e-324"). Refused, with the reason in `why` when given: "" and any
// whitespace (" 12", "12 "), units ("12mm"), hexadecimal ("0x1p3"), "inf", "nan", and numbers
// beyond the range of a double ("1e400") or that underflow to zero from a non-zero text ("1e-400").
#include <optional>
#include <string>
#include <string_view>

namespace avs::io {
std::optional<double> ParseDouble(std::string_view text, std::string* why = nullptr);
// A decimal integer ("-12", "+7"); "1e3", "12.0", " 1" and anything beyond 64 bits are refused.
std::optional<long long> ParseInteger(std::string_view text, std::string* why = nullptr);

// The shortest text that reads back (ParseDouble, strtod, YAML, JSON) as exactly v. Non-finite
// values, which no avs file may hold, are written as .nan / .inf / -.inf (YAML's spelling) so
// that a reader refuses them instead of misreading them.
std::string ExactNumber(double v);
}  // namespace avs::io

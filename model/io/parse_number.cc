#include "model/io/parse_number.h"

#include <charconv>
#include <cmath>
#include <system_error>

namespace avs::io {

namespace {

// The text without one leading '+', when a digit or '.' follows it (from_chars takes no '+').
std::string_view WithoutPlus(std::string_view text) {
  std::string_view s(text);
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  return s;
}

bool SetWhy(std::string* why, const char* message) {
  if (why) *why = message;
  return false;
}

}  // namespace

std::optional<double> ParseDouble(std::string_view text, std::string* why) {
  const std::string_view s = WithoutPlus(text);
  if (s.empty()) return SetWhy(why, "expected a number"), std::nullopt;
  // Only digits, signs, '.', 'e'/'E': this refuses "inf", "nan", "0x1p3" and whitespace before
  // from_chars sees them (from_chars itself would read "inf" and "nan").
  for (char c : s)
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '-' || c == '+'))
      return SetWhy(why, "expected a number"), std::nullopt;
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) return SetWhy(why, "number out of range"), std::nullopt;
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
    return SetWhy(why, "expected a number"), std::nullopt;
  return v;
}

std::optional<long long> ParseInteger(std::string_view text, std::string* why) {
  const std::string_view s = WithoutPlus(text);
  if (s.empty()) return SetWhy(why, "expected an integer"), std::nullopt;
  long long v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (r.ec == std::errc::result_out_of_range) return SetWhy(why, "integer out of range"), std::nullopt;
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return SetWhy(why, "expected an integer"), std::nullopt;
  return v;
}

std::string ExactNumber(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace avs::io

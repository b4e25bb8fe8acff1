#pragma once
// Padding for the terminal tables (avs check, avs identify): columns as wide as their longest
// entry. Names are the user's (link, part, camera names of any length), so fixed printf widths
// break the table and fixed buffers cut the names.
#include <cstdio>
#include <string>

namespace avs {

inline std::string PadRight(const std::string& text, size_t width) {
  return text.size() >= width ? text : text + std::string(width - text.size(), ' ');
}

inline std::string PadLeft(const std::string& text, size_t width) {
  return text.size() >= width ? text : std::string(width - text.size(), ' ') + text;
}

// `value` in %.<digits>f, right-aligned in `width` characters.
inline std::string FixedNumber(double value, int digits, size_t width) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return PadLeft(buf, width);
}

}  // namespace avs

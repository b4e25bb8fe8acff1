#pragma once
// Units inside avs: lengths in millimetres, angles in radians, everywhere below model/.
// Files a person writes declare their units (in, mm, m; deg, rad); model/io converts once on
// load, and reports say their unit beside every number.
#include <cmath>
#include <optional>
#include <string>

namespace avs {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kMillimetresPerInch = 25.4;

inline constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
inline constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }

// A length unit a person may write in a file, and its size in millimetres.
struct LengthUnit {
  std::string name;        // as written: "mm", "in", "m", "cm", "um"
  double millimetres = 1;  // size of one unit in mm
};
// An angle unit: "deg" or "rad".
struct AngleUnit {
  std::string name;
  double radians = 1;  // size of one unit in rad
};

// nullopt when the name is not a known unit.
std::optional<LengthUnit> ParseLengthUnit(const std::string& name);
std::optional<AngleUnit> ParseAngleUnit(const std::string& name);

}  // namespace avs

#include "model/units.h"

namespace avs {

std::optional<LengthUnit> ParseLengthUnit(const std::string& name) {
  if (name == "mm") return LengthUnit{name, 1.0};
  if (name == "cm") return LengthUnit{name, 10.0};
  if (name == "m") return LengthUnit{name, 1000.0};
  if (name == "um") return LengthUnit{name, 1e-3};
  if (name == "in" || name == "inch") return LengthUnit{"in", kMillimetresPerInch};
  return std::nullopt;
}

std::optional<AngleUnit> ParseAngleUnit(const std::string& name) {
  if (name == "deg") return AngleUnit{name, kPi / 180.0};
  if (name == "rad") return AngleUnit{name, 1.0};
  if (name == "mrad") return AngleUnit{name, 1e-3};
  if (name == "arcmin") return AngleUnit{name, kPi / (180.0 * 60.0)};
  if (name == "arcsec") return AngleUnit{name, kPi / (180.0 * 3600.0)};
  return std::nullopt;
}

}  // namespace avs

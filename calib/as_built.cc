#include "calib/as_built.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace avs {

io::AsBuiltBlock MakeAsBuiltBlock(const IdentificationResult& r, const std::string& source) {
  io::AsBuiltBlock b;
  const int ne = 4 * r.layout.num_links;
  b.link_errors = r.link_errors;
  b.link_error_sigma = r.sigma.head(ne);
  b.determined.assign(r.determined.begin(), r.determined.begin() + ne);
  for (int k = 0; k < ne; ++k)
    if (!std::isfinite(b.link_error_sigma[k])) b.determined[k] = false;
  // Link errors, then the camera mounts (6 each): what the compensated sweeps of avs design need.
  const int nm = ne + 6 * static_cast<int>(r.link_from_camera.size());
  if (r.covariance.size() > 0) b.covariance = r.covariance.topLeftCorner(nm, nm);
  b.mounts = r.link_from_camera;
  b.source = source;
  return b;
}

Head CompensatedModel(const Head& nominal, const io::AsBuiltBlock& block) {
  return nominal.WithErrors(block.link_errors, block.mounts);
}

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kPass: return "PASS";
    case Verdict::kFail: return "FAIL";
    case Verdict::kUndetermined: return "UNDETERMINED";
  }
  return "?";
}

Verdict JudgeError(double value, double sigma, bool determined, double tolerance, double k) {
  if (!determined || !std::isfinite(sigma)) return Verdict::kUndetermined;
  if (std::abs(value) + k * sigma <= tolerance) return Verdict::kPass;
  if (std::abs(value) - k * sigma > tolerance) return Verdict::kFail;
  return Verdict::kUndetermined;
}

CheckReport CheckAsBuilt(const Head& head, const io::AsBuiltBlock& b, const TolerancePlan& plan, double confidence) {
  CheckReport rep;
  rep.confidence = confidence;
  rep.k = TwoSidedNormalQuantile(confidence);
  for (const PlanPart& part : plan.parts) {
    bool all_pass = true, any_fail = false;
    for (int link : part.links) {
      for (int p = 0; p < 4; ++p) {
        const int k = 4 * link + p;
        CheckLine line;
        line.part = part.name, line.link = link, line.parameter = p;
        line.value = b.link_errors[k];
        line.sigma = b.link_error_sigma[k];
        line.determined = b.determined[k];
        line.tolerance = part.features[p].tolerance;
        line.verdict = JudgeError(line.value, line.sigma, line.determined, line.tolerance, rep.k);
        all_pass = all_pass && line.verdict == Verdict::kPass;
        any_fail = any_fail || line.verdict == Verdict::kFail;
        rep.lines.push_back(line);
      }
    }
    (void)head;
    rep.parts.emplace_back(part.name, any_fail ? Verdict::kFail : all_pass ? Verdict::kPass : Verdict::kUndetermined);
    rep.any_fail = rep.any_fail || any_fail;
  }
  return rep;
}

std::string CheckReport::Format(const Head& head, const io::FileUnits& units) const {
  std::ostringstream s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "confidence %.4g: k = %.4f  (PASS |x|+k*sigma <= tol, FAIL |x|-k*sigma > tol)\n", confidence, k);
  s << buf;
  std::snprintf(buf, sizeof buf, "%-10s %-14s %14s %14s %14s  %s\n", "part", "parameter", "value", "sigma", "tolerance", "verdict");
  s << buf;
  for (const CheckLine& l : lines) {
    const bool ang = DhIsAngular(l.parameter);
    const double scale = ang ? units.angle.radians : units.length.millimetres;
    const std::string unit = ang ? units.angle.name : units.length.name;
    const std::string label = head.ErrorLabel(4 * l.link + l.parameter);
    if (l.determined && std::isfinite(l.sigma))
      std::snprintf(buf, sizeof buf, "%-10s %-14s %11.6f %-2s %11.6f %-2s %11.6f %-2s  %s\n", l.part.c_str(), label.c_str(),
                    l.value / scale, unit.c_str(), l.sigma / scale, unit.c_str(), l.tolerance / scale, unit.c_str(), VerdictName(l.verdict));
    else
      std::snprintf(buf, sizeof buf, "%-10s %-14s %14s %14s %11.6f %-2s  %s (not measurable by this data)\n", l.part.c_str(),
                    label.c_str(), "-", "-", l.tolerance / scale, unit.c_str(), VerdictName(l.verdict));
    s << buf;
  }
  s << "parts:";
  for (const auto& [name, v] : parts) s << " " << name << " " << VerdictName(v) << ";";
  s << "\n";
  return s.str();
}

std::string CheckReport::Json(const Head& head) const {
  std::ostringstream s;
  s.precision(17);
  s << "{\"confidence\": " << confidence << ", \"k\": " << k << ", \"any_fail\": " << (any_fail ? "true" : "false")
    << ", \"lines\": [";
  for (size_t i = 0; i < lines.size(); ++i) {
    const CheckLine& l = lines[i];
    s << (i ? ", " : "") << "{\"part\": \"" << l.part << "\", \"parameter\": \"" << head.ErrorLabel(4 * l.link + l.parameter)
      << "\", \"value\": " << l.value << ", \"sigma\": ";
    if (l.determined && std::isfinite(l.sigma)) s << l.sigma; else s << "null";
    s << ", \"tolerance\": " << l.tolerance << ", \"verdict\": \"" << VerdictName(l.verdict) << "\"}";
  }
  s << "], \"parts\": {";
  for (size_t i = 0; i < parts.size(); ++i) s << (i ? ", " : "") << "\"" << parts[i].first << "\": \"" << VerdictName(parts[i].second) << "\"";
  s << "}, \"units\": \"rad, mm\"}\n";
  return s.str();
}

}  // namespace avs

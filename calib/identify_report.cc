#include "calib/identify_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "calib/as_built.h"

namespace avs {

namespace {

// Scale and unit name of parameter i in the report (file units for link errors and mount or
// target translations, the file's angle unit for rotations, px or none for intrinsics).
void UnitOf(const IdentifyLayout& layout, const ReportContext& ctx, int i, double* scale, std::string* unit) {
  if (layout.IsLinkError(i)) {
    const bool ang = DhIsAngular(i % 4);
    *scale = ang ? ctx.units.angle.radians : ctx.units.length.millimetres;
    *unit = ang ? ctx.units.angle.name : ctx.units.length.name;
  } else if (i < layout.TargetOffset() + 6) {
    const int k = (i - layout.MountOffset(0)) % 6;
    *scale = k < 3 ? ctx.units.length.millimetres : ctx.units.angle.radians;
    *unit = k < 3 ? ctx.units.length.name : ctx.units.angle.name;
  } else {
    const int k = (i - layout.IntrinsicsOffset(0)) % kIntrinsicsSize;
    *scale = 1;
    *unit = k < 4 ? "px" : "";
  }
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') { o += "\\n"; continue; }
    o += c;
  }
  return o + "\"";
}

std::string JsonNum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string VerdictOf(const IdentificationResult& r, const ReportContext& ctx, int i, double k) {
  if (!r.determined[i]) return "UNDETERMINED";
  if (!r.layout.IsLinkError(i) || ctx.tolerance.size() == 0) return "";
  return VerdictName(JudgeError(r.estimate[i], r.sigma[i], true, ctx.tolerance[i], k));
}

}  // namespace

std::string FormatIdentificationReport(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx) {
  std::ostringstream s;
  char buf[320];
  const double k = TwoSidedNormalQuantile(ctx.confidence);
  s << "avs identify: " << r.message << "\n";
  std::snprintf(buf, sizeof buf, "%d frames, %d corners; residual sigma %.4f px per axis; cost per corner %.4g -> %.4g\n",
                data.num_frames(), r.num_corners, r.residual_sigma, r.cost_before, r.cost_after);
  s << buf;
  for (const std::string& w : r.warnings) s << "warning: " << w << "\n";
  s << "\nidentifiability before the solve (nominal head, assumed noise):\n" << r.before.Describe(r.layout.labels);
  s << "resolved: " << r.gauge_resolution << "\n";
  s << "identifiability at the solution:\n" << r.after.Describe(r.layout.labels);
  s << "\nparameters";
  if (ctx.tolerance.size()) {
    std::snprintf(buf, sizeof buf, " (verdicts against plan '%s' at confidence %.3g, k = %.3f)", ctx.plan_name.c_str(), ctx.confidence, k);
    s << buf;
  }
  s << ":\n";
  std::snprintf(buf, sizeof buf, "  %-24s %16s %14s %14s  %s\n", "parameter", "value", "sigma", "tolerance", "verdict");
  s << buf;
  for (int i = 0; i < r.layout.size(); ++i) {
    double scale;
    std::string unit;
    UnitOf(r.layout, ctx, i, &scale, &unit);
    const std::string tol = r.layout.IsLinkError(i) && ctx.tolerance.size() ? [&] {
      char t[40];
      std::snprintf(t, sizeof t, "%11.6f %-2s", ctx.tolerance[i] / scale, unit.c_str());
      return std::string(t);
    }() : std::string(14, ' ');
    const double shown = r.layout.IsLinkError(i) || i >= r.layout.IntrinsicsOffset(0) ? r.estimate[i] : r.estimate[i];
    if (r.determined[i]) {
      std::snprintf(buf, sizeof buf, "  %-24s %13.6f %-2s %11.6f %-2s %s  %s\n", r.layout.labels[i].c_str(), shown / scale,
                    unit.c_str(), r.sigma[i] / scale, unit.c_str(), tol.c_str(), VerdictOf(r, ctx, i, k).c_str());
    } else {
      std::snprintf(buf, sizeof buf, "  %-24s %16s %14s %s  UNDETERMINED (held at %g; not measurable by this data)\n",
                    r.layout.labels[i].c_str(), "-", "-", tol.c_str(), r.estimate[i] / scale);
    }
    s << buf;
  }
  s << "  (mount and target rows are corrections to the nominal mount and to the solvePnP start pose)\n";
  s << "\nreprojection RMS (px per axis), before -> after:\n";
  std::snprintf(buf, sizeof buf, "  all corners   %9.4f -> %.4f\n", r.rms_before, r.rms_after);
  s << buf;
  for (const ReprojectionRms& c : r.rms_per_camera) {
    std::snprintf(buf, sizeof buf, "  camera %-8s %9.4f -> %.4f  (%d corners)\n", c.name.c_str(), c.before, c.after, c.corners);
    s << buf;
  }
  for (const ReprojectionRms& f : r.rms_per_frame) {
    std::snprintf(buf, sizeof buf, "  frame %-9s %9.4f -> %.4f  (%d corners)\n", f.name.c_str(), f.before, f.after, f.corners);
    s << buf;
  }
  s << "\ndown-weighted by the " << "robust loss (|r| above its scale): " << r.down_weighted.size() << "\n";
  for (const ObservationFlag& f : r.down_weighted) {
    std::snprintf(buf, sizeof buf, "  frame %s camera %s tag %d corner %d: %.3f px\n", data.FrameName(f.frame).c_str(),
                  ctx.head->cameras()[f.camera].name.c_str(), f.tag_id, f.corner, f.residual);
    s << buf;
  }
  return s.str();
}

std::string FormatIdentificationJson(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx) {
  std::ostringstream s;
  const double k = TwoSidedNormalQuantile(ctx.confidence);
  s << "{\n  \"converged\": " << (r.converged ? "true" : "false") << ",\n  \"message\": " << JsonString(r.message)
    << ",\n  \"units\": \"internal: rad, mm, px\",\n  \"frames\": " << data.num_frames() << ",\n  \"corners\": " << r.num_corners
    << ",\n  \"residual_sigma_px\": " << JsonNum(r.residual_sigma) << ",\n  \"rms_before_px\": " << JsonNum(r.rms_before)
    << ",\n  \"rms_after_px\": " << JsonNum(r.rms_after) << ",\n  \"gauge_resolution\": " << JsonString(r.gauge_resolution);
  auto analysis = [&](const char* name, const IdentifiabilityAnalysis& a) {
    s << ",\n  \"" << name << "\": {\"rank\": " << a.rank << ", \"parameters\": " << a.num_parameters
      << ", \"condition_number\": " << JsonNum(a.condition_number) << ", \"cannot_determine\": [";
    for (size_t i = 0; i < a.null_directions.size(); ++i)
      s << (i ? ", " : "") << JsonString(a.null_directions[i].Describe(r.layout.labels));
    s << "]}";
  };
  analysis("identifiability_before", r.before);
  analysis("identifiability_after", r.after);
  s << ",\n  \"parameters\": [";
  for (int i = 0; i < r.layout.size(); ++i) {
    s << (i ? "," : "") << "\n    {\"name\": " << JsonString(r.layout.labels[i]) << ", \"determined\": " << (r.determined[i] ? "true" : "false")
      << ", \"value\": " << (r.determined[i] ? JsonNum(r.estimate[i]) : "null")
      << ", \"sigma\": " << (r.determined[i] ? JsonNum(r.sigma[i]) : "null");
    if (r.layout.IsLinkError(i) && ctx.tolerance.size()) s << ", \"tolerance\": " << JsonNum(ctx.tolerance[i]);
    s << ", \"verdict\": " << JsonString(VerdictOf(r, ctx, i, k)) << "}";
  }
  s << "\n  ],\n  \"rms_per_camera\": [";
  for (size_t i = 0; i < r.rms_per_camera.size(); ++i)
    s << (i ? ", " : "") << "{\"camera\": " << JsonString(r.rms_per_camera[i].name) << ", \"before\": " << JsonNum(r.rms_per_camera[i].before)
      << ", \"after\": " << JsonNum(r.rms_per_camera[i].after) << "}";
  s << "],\n  \"rms_per_frame\": [";
  for (size_t i = 0; i < r.rms_per_frame.size(); ++i)
    s << (i ? ", " : "") << "{\"frame\": " << JsonString(r.rms_per_frame[i].name) << ", \"before\": " << JsonNum(r.rms_per_frame[i].before)
      << ", \"after\": " << JsonNum(r.rms_per_frame[i].after) << "}";
  s << "],\n  \"down_weighted\": [";
  for (size_t i = 0; i < r.down_weighted.size(); ++i) {
    const ObservationFlag& f = r.down_weighted[i];
    s << (i ? ", " : "") << "{\"frame\": " << JsonString(data.FrameName(f.frame)) << ", \"camera\": "
      << JsonString(ctx.head->cameras()[f.camera].name) << ", \"tag\": " << f.tag_id << ", \"corner\": " << f.corner
      << ", \"residual_px\": " << JsonNum(f.residual) << "}";
  }
  s << "],\n  \"warnings\": [";
  for (size_t i = 0; i < r.warnings.size(); ++i) s << (i ? ", " : "") << JsonString(r.warnings[i]);
  s << "],\n  \"correlation\": [";
  for (int i = 0; i < r.correlation.rows(); ++i) {
    s << (i ? ",\n    [" : "\n    [");
    for (int j = 0; j < r.correlation.cols(); ++j) s << (j ? ", " : "") << JsonNum(r.correlation(i, j));
    s << "]";
  }
  s << "]\n}\n";
  return s.str();
}

TruthComparison CompareWithTruth(const IdentificationResult& r, const Eigen::VectorXd& truth) {
  TruthComparison t;
  double sum = 0;
  for (int k = 0; k < truth.size(); ++k) {
    if (!r.determined[k] || !(r.sigma[k] > 0)) continue;
    TruthComparison::Line l;
    l.index = k;
    l.truth = truth[k];
    l.estimate = r.link_errors[k];
    l.sigma = r.sigma[k];
    l.z = (l.estimate - l.truth) / l.sigma;
    t.max_abs_z = std::max(t.max_abs_z, std::abs(l.z));
    sum += l.z * l.z;
    if (std::abs(l.z) <= 3) ++t.within_3_sigma;
    t.lines.push_back(l);
  }
  if (!t.lines.empty()) t.rms_z = std::sqrt(sum / t.lines.size());
  return t;
}

std::string FormatTruthComparison(const IdentificationResult& r, const CaptureData& data,
                                  const calib::GroundTruth& truth, const ReportContext& ctx) {
  const Head& head = *data.head;
  const TruthComparison t = CompareWithTruth(r, truth.link_errors);
  std::ostringstream os;
  char buf[256];
  os << "\nagainst the dataset's ground truth (determined link errors; z = (estimate - truth) / sigma):\n";
  std::snprintf(buf, sizeof buf, "  %-14s %12s %12s %12s %7s\n", "parameter", "truth", "estimate", "sigma", "z");
  os << buf;
  for (const auto& l : t.lines) {
    const bool ang = DhIsAngular(l.index % 4);
    const double s = ang ? ctx.units.angle.radians : ctx.units.length.millimetres;
    std::snprintf(buf, sizeof buf, "  %-14s %12.5g %12.5g %12.3g %7.2f %s\n", head.ErrorLabel(l.index).c_str(),
                  l.truth / s, l.estimate / s, l.sigma / s, l.z,
                  (ang ? ctx.units.angle.name : ctx.units.length.name).c_str());
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "  %d of %zu within 3 sigma; max |z| %.2f, rms z %.2f\n", t.within_3_sigma,
                t.lines.size(), t.max_abs_z, t.rms_z);
  os << buf;
  return os.str();
}

}  // namespace avs

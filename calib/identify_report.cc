#include "calib/identify_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calib/as_built.h"
#include "model/text_columns.h"

namespace avs {

namespace {

// Scale and unit name of parameter i in the report (file units for link errors and mount or
// target translations, the file's angle unit for rotations, px or none for intrinsics).
void UnitOf(const IdentifyLayout& layout, const ReportContext& ctx, int i, double* scale, std::string* unit) {
  if (layout.IsLinkError(i)) {
    const bool ang = DhIsAngular(i % 4);
    *scale = ang ? ctx.units.angle.radians : ctx.units.length.millimetres;
    *unit = ang ? ctx.units.angle.name : ctx.units.length.name;
  } else if (layout.KindOf(i) != IdentifyLayout::Kind::kIntrinsics) {
    const int k = i - layout.BlockStart(i);
    *scale = k < 3 ? ctx.units.length.millimetres : ctx.units.angle.radians;
    *unit = k < 3 ? ctx.units.length.name : ctx.units.angle.name;
  } else {
    const int k = (i - layout.IntrinsicsOffset(0)) % kIntrinsicsSize;
    *scale = 1;
    *unit = k < 4 ? "px" : "";
  }
}

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The JSON's "kind" of a parameter: what apps/report counts as a link error.
const char* ParameterKindName(IdentifyLayout::Kind kind) {
  switch (kind) {
    case IdentifyLayout::Kind::kLinkError: return "link_error";
    case IdentifyLayout::Kind::kMount: return "mount";
    case IdentifyLayout::Kind::kTarget: return "target";
    case IdentifyLayout::Kind::kIntrinsics: return "intrinsics";
    case IdentifyLayout::Kind::kDevice: return "device";
    case IdentifyLayout::Kind::kTool: return "tool";
  }
  return "?";
}

// The per-error verdict column (a part's verdict is `avs check`'s, calib/as_built.h).
std::string VerdictOf(const IdentificationResult& r, const ReportContext& ctx, int i, double k) {
  if (!r.measured[i]) return "UNDETERMINED";
  if (!r.layout.IsLinkError(i) || ctx.tolerance.size() == 0) return "";
  if (!r.noise.trusted) return "UNDETERMINED (noise model not trusted)";
  return VerdictName(JudgeError(r.estimate[i], r.sigma[i], true, ctx.tolerance[i], k));
}

// A combination in the report's units: coefficients c_i·scale_i/scale_lead, value in the lead's unit.
std::string DescribeInUnits(const EstimableCombination& c, const IdentificationResult& r, const ReportContext& ctx,
                            double* value, double* sigma, std::string* unit) {
  double lead_scale;
  UnitOf(r.layout, ctx, c.terms[0].first, &lead_scale, unit);
  EstimableCombination shown = c;
  for (auto& [i, coef] : shown.terms) {
    double sc;
    std::string u;
    UnitOf(r.layout, ctx, i, &sc, &u);
    coef *= sc / lead_scale;
  }
  *value = c.value / lead_scale;
  *sigma = c.sigma / lead_scale;
  return shown.Describe(r.layout.labels);
}

// Parameters no observation sees: those the analysis finds alone in a null direction (the
// "does not change any observation" of calib/identifiability.h), before or after the solve. With
// pose measurements and no corners, every camera mount and target pose is one (held where it
// starts, IdentifyProblem::reference); with corners, e.g. a camera that sees nothing.
std::vector<bool> UnseenParameters(const IdentificationResult& r) {
  std::vector<bool> unseen(r.layout.size(), false);
  for (const IdentifiabilityAnalysis* a : {&r.before, &r.after})
    for (const NullDirection& d : a->null_directions) {
      bool alone = true;
      for (const auto& [k, c] : d.components) alone = alone && k == d.resolved_by;
      if (alone && d.resolved_by >= 0 && d.resolved_by < r.layout.size()) unseen[d.resolved_by] = true;
    }
  return unseen;
}

// Why the unseen parameters are unseen, for the report's lines.
std::string UnseenReason(const IdentificationResult& r) {
  if (r.num_corners == 0 && r.num_poses > 0)
    return "no corners: the cameras and targets take no part in pose measurements alone";
  return "no observation depends on them";
}

// Labels grouped by block: "mount[cam] (tx ty tz rx ry rz), target (tx ty tz rx ry rz)".
std::string GroupedLabels(const std::vector<std::string>& labels, const std::vector<int>& which) {
  std::vector<std::pair<std::string, std::string>> groups;  // block, its suffixes
  for (int i : which) {
    const std::string& l = labels[i];
    const size_t dot = l.rfind('.');
    const std::string block = dot == std::string::npos ? l : l.substr(0, dot);
    const std::string part = dot == std::string::npos ? "" : l.substr(dot + 1);
    if (groups.empty() || groups.back().first != block) groups.push_back({block, part});
    else groups.back().second += " " + part;
  }
  std::string s;
  for (const auto& [block, parts] : groups) s += (s.empty() ? "" : ", ") + block + (parts.empty() ? "" : " (" + parts + ")");
  return s;
}

// IdentifiabilityAnalysis::Describe with the directions of unseen parameters said once, grouped
// (a pose-only problem would otherwise list twelve "does not change any observation" lines).
std::string DescribeAnalysis(const IdentifiabilityAnalysis& a, const IdentificationResult& r,
                             const std::vector<bool>& unseen) {
  IdentifiabilityAnalysis seen = a;
  seen.null_directions.clear();
  std::vector<int> alone;
  for (const NullDirection& d : a.null_directions) {
    bool only = true;
    for (const auto& [k, c] : d.components) only = only && k == d.resolved_by;
    if (only && d.resolved_by >= 0 && unseen[d.resolved_by]) alone.push_back(d.resolved_by);
    else seen.null_directions.push_back(d);
  }
  std::string text = seen.Describe(r.layout.labels);
  if (alone.empty()) return text;
  const std::string all = "  every parameter is determined by the data\n";
  if (const size_t at = text.find(all); at != std::string::npos)
    text.replace(at, all.size(), "  every other parameter is determined by the data\n");
  std::sort(alone.begin(), alone.end());
  return text + "  not seen by any observation (" + UnseenReason(r) + "), held where they start: " +
         GroupedLabels(r.layout.labels, alone) + "\n";
}

}  // namespace

std::string FormatIdentificationReport(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx) {
  std::ostringstream s;
  char buf[320];
  const double k = TwoSidedNormalQuantile(ctx.confidence);
  s << "avs identify: " << r.message << "\n";
  std::snprintf(buf, sizeof buf, "%d frames, %d corners; cost per corner %.4g -> %.4g\n", data.num_frames(),
                r.num_corners, r.cost_before, r.cost_after);
  if (r.num_corners == 0) std::snprintf(buf, sizeof buf, "%d frames, no corners\n", data.num_frames());
  s << buf;
  if (r.num_poses > 0) s << r.num_poses << " pose measurements (given sigma)\n";
  s << "noise (errors in variables): ";
  if (r.num_corners > 0)
    s << "pixel sigma " << r.noise.pixel_sigma << " px per axis (estimated, redundancy " << r.noise.pixel_redundancy << ")";
  else
    s << "no pixel sigma (no corners)";
  for (int j = 0; j < r.noise.joint_sigma.size(); ++j) {
    const Joint& jt = ctx.head->joints()[j];
    const bool rev = jt.type == JointType::kRevolute;
    std::snprintf(buf, sizeof buf, "; %s %.4g %s (%s, redundancy %.1f)", jt.name.c_str(),
                  rev ? RadToDeg(r.noise.joint_sigma[j]) : r.noise.joint_sigma[j], rev ? "deg" : "mm",
                  r.noise.joint_sigma_estimated[j] ? "estimated" : "given",
                  j < r.noise.joint_redundancy.size() ? r.noise.joint_redundancy[j] : 0.0);
    s << buf;
  }
  s << "\n";
  if (!r.noise.trusted) s << "THE NOISE MODEL CANNOT BE TRUSTED: " << r.noise.note << "no PASS/FAIL\n";
  for (const std::string& w : r.warnings) s << "warning: " << w << "\n";
  const std::vector<bool> unseen = UnseenParameters(r);
  s << "\nidentifiability before the solve (nominal head, assumed noise):\n" << DescribeAnalysis(r.before, r, unseen);
  s << "resolved: " << r.gauge_resolution << "\n";
  for (const std::string& a : r.absorbed) s << "absorbed: " << a << "\n";
  if (!r.reference.empty()) s << "reference: " << r.reference << "\n";
  for (const std::string& k : r.skipped) s << "skipped: " << k << "\n";
  s << "identifiability at the solution:\n" << DescribeAnalysis(r.after, r, unseen);
  std::snprintf(buf, sizeof buf,
                "estimability: %d weak direction(s); a value is MEASURED when its weak part can move it by at most %.0f %% of "
                "its sigma for any gauge within the parameters' physical range\n",
                r.estimability.weak_dimension(), 100 * r.estimability.negligible);
  s << buf;
  s << "\nparameters";
  if (ctx.tolerance.size()) {
    std::snprintf(buf, sizeof buf, " at confidence %.3g, k = %.3f)", ctx.confidence, k);
    s << " (verdicts against plan '" << ctx.plan_name << "'" << buf;
  }
  s << ":\n";
  // Columns as wide as the longest label and unit (the user's link and camera names).
  size_t label_w = 9, unit_w = 2;
  for (int i = 0; i < r.layout.size(); ++i) {
    double scale;
    std::string unit;
    UnitOf(r.layout, ctx, i, &scale, &unit);
    label_w = std::max(label_w, r.layout.labels[i].size());
    unit_w = std::max(unit_w, unit.size());
  }
  const size_t value_w = 12 + unit_w;
  s << "  " << PadRight("parameter", label_w) << " " << PadLeft("value", value_w) << " " << PadLeft("sigma", value_w) << " "
    << PadLeft("tolerance", value_w) << "  verdict\n";
  if (!r.noise.trusted)
    s << "  (the noise model is not trusted: every sigma below assumes noise the data contradict, so it is not an "
         "uncertainty to use, and no verdict is given)\n";
  for (int i = 0; i < r.layout.size(); ++i) {
    double scale;
    std::string unit;
    UnitOf(r.layout, ctx, i, &scale, &unit);
    auto number = [&](double v) { return FixedNumber(v, 6, 11) + " " + PadRight(unit, unit_w); };
    const std::string tol = r.layout.IsLinkError(i) && ctx.tolerance.size() ? number(ctx.tolerance[i] / scale)
                                                                             : std::string(value_w, ' ');
    char held[64];
    std::snprintf(held, sizeof held, "%.4g%s%s", r.estimate[i] / scale, unit.empty() ? "" : " ", unit.c_str());
    s << "  " << PadRight(r.layout.labels[i], label_w) << " ";
    if (r.measured[i])
      s << number(r.estimate[i] / scale) << " " << number(r.sigma[i] / scale) << " " << tol << "  " << VerdictOf(r, ctx, i, k);
    else
      s << PadLeft("-", value_w) << " " << PadLeft("-", value_w) << " " << tol << "  "
        << (unseen[i] ? std::string("not seen by any observation (held at ") + held + ")"
                      : std::string("not measured on its own (this gauge shows ") + held + ")");
    s << "\n";
    if (!r.measured[i] && r.layout.IsLinkError(i)) s << "      " << WeakDirectionNote(r, i) << "\n";
  }
  s << "\nestimable combinations of link errors not measured on their own (coefficients in the units shown):\n";
  if (r.combinations.empty()) s << "  none\n";
  for (const EstimableCombination& c : r.combinations) {
    double v, sg;
    std::string unit;
    const std::string d = DescribeInUnits(c, r, ctx, &v, &sg, &unit);
    std::snprintf(buf, sizeof buf, " = %12.6f %s sigma %.6f %s\n", v, unit.c_str(), sg, unit.c_str());
    s << "  " << PadRight(d, 60) << buf;
  }
  std::vector<std::string> notes;
  if (r.num_corners > 0) notes.push_back("mount and target rows are corrections to the nominal mount and to the solvePnP start pose");
  if (!r.layout.pose_blocks.empty()) notes.push_back("device and tool rows to their start poses (docs/pose-measurements.md)");
  for (size_t n = 0; n < notes.size(); ++n) s << (n ? "; " : "  (") << notes[n] << (n + 1 == notes.size() ? ")\n" : "");
  if (r.num_corners == 0) {
    s << "\nreprojection RMS: no corners (pose measurements only)\n";
  } else {
    s << "\nreprojection RMS (px per axis), before -> after:\n";
    std::snprintf(buf, sizeof buf, "  all corners   %9.4f -> %.4f\n", r.rms_before, r.rms_after);
    s << buf;
    for (const ReprojectionRms& c : r.rms_per_camera) {
      std::snprintf(buf, sizeof buf, "  camera %-8s %9.4f -> %.4f  (%d corners)\n", c.name.c_str(), c.before, c.after, c.corners);
      s << buf;
    }
    // Frames without corners (a pose measurement's own frame, or no tag seen) on one line.
    std::vector<std::string> cornerless;
    for (const ReprojectionRms& f : r.rms_per_frame) {
      if (f.corners == 0) {
        cornerless.push_back(f.name);
        continue;
      }
      std::snprintf(buf, sizeof buf, "  frame %-9s %9.4f -> %.4f  (%d corners)\n", f.name.c_str(), f.before, f.after, f.corners);
      s << buf;
    }
    if (!cornerless.empty()) {
      s << "  " << cornerless.size() << " frame(s) without corners" << (r.num_poses > 0 ? " (pose measurements only, or no tag seen)" : "")
        << ":";
      for (const std::string& f : cornerless) s << " " << f;
      s << "\n";
    }
  }
  if (!r.pose_rms.empty()) {
    s << "\npose measurements, RMS per axis of the error in the measured tool frame, before -> after:\n";
    for (const PoseRms& p : r.pose_rms) {
      std::snprintf(buf, sizeof buf, "  device %-8s %9.4f -> %.4f mm  %9.5f -> %.5f deg  (%d measurements)\n",
                    p.device.c_str(), p.position_before, p.position_after, RadToDeg(p.angle_before),
                    RadToDeg(p.angle_after), p.measurements);
      s << buf;
    }
  }
  if (r.num_corners == 0) return s.str();  // no robust loss without corners (pose residuals are not robustified)
  std::snprintf(buf, sizeof buf, "\ndown-weighted by the robust loss (|r| above its scale): %zu of %d corners (%.1f %%; a "
                "warning above %.0f %%)\n", r.down_weighted.size(), r.num_corners,
                r.num_corners ? 100.0 * r.down_weighted.size() / r.num_corners : 0.0, 100 * kDownWeightedShareWarning);
  s << buf;
  for (const ObservationFlag& f : r.down_weighted) {
    std::snprintf(buf, sizeof buf, "  frame %s camera %s tag %d corner %d: %.3f px\n", data.FrameName(f.frame).c_str(),
                  ctx.head->cameras()[f.camera].name.c_str(), f.tag_id, f.corner, f.residual);
    s << buf;
  }
  return s.str();
}

std::string FormatIdentificationJson(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx) {
  const double k = TwoSidedNormalQuantile(ctx.confidence);
  nlohmann::json j;
  j["schema_version"] = 2;
  j["converged"] = r.converged;
  j["message"] = r.message;
  j["units"] = "internal: rad, mm, px";
  j["frames"] = data.num_frames();
  j["corners"] = r.num_corners;
  j["residual_sigma_px"] = Num(r.residual_sigma);
  j["rms_before_px"] = Num(r.rms_before);
  j["rms_after_px"] = Num(r.rms_after);
  if (r.num_poses > 0) {
    nlohmann::json pr = nlohmann::json::array();
    for (const PoseRms& p : r.pose_rms)
      pr.push_back({{"device", p.device}, {"measurements", p.measurements}, {"position_rms_before_mm", Num(p.position_before)},
                    {"position_rms_after_mm", Num(p.position_after)}, {"angle_rms_before_rad", Num(p.angle_before)},
                    {"angle_rms_after_rad", Num(p.angle_after)}});
    j["pose_measurements"] = {{"count", r.num_poses}, {"per_device", pr}};
  }
  j["gauge_resolution"] = r.gauge_resolution;
  j["covariance_method"] = r.covariance_method;
  nlohmann::json noise = {{"pixel_sigma_px", Num(r.noise.pixel_sigma)}, {"pixel_redundancy", Num(r.noise.pixel_redundancy)},
                          {"trusted", r.noise.trusted}, {"note", r.noise.note}};
  nlohmann::json joints = nlohmann::json::array();
  for (int q = 0; q < r.noise.joint_sigma.size(); ++q)
    joints.push_back({{"joint", ctx.head->joints()[q].name}, {"sigma", Num(r.noise.joint_sigma[q])},
                      {"estimated", static_cast<bool>(r.noise.joint_sigma_estimated[q])},
                      {"redundancy", q < r.noise.joint_redundancy.size() ? Num(r.noise.joint_redundancy[q]) : nullptr}});
  noise["joints"] = joints;
  j["noise"] = noise;
  auto analysis = [&](const IdentifiabilityAnalysis& a) {
    nlohmann::json cannot = nlohmann::json::array();
    for (const NullDirection& d : a.null_directions) cannot.push_back(d.Describe(r.layout.labels));
    return nlohmann::json{{"rank", a.rank}, {"parameters", a.num_parameters}, {"condition_number", Num(a.condition_number)},
                          {"cannot_determine", cannot}};
  };
  j["identifiability_before"] = analysis(r.before);
  j["identifiability_after"] = analysis(r.after);
  j["weak_dimension"] = r.estimability.weak_dimension();
  nlohmann::json params = nlohmann::json::array();
  for (int i = 0; i < r.layout.size(); ++i) {
    // "determined" kept beside "measured" (same meaning) for readers of schema 1 (apps/report).
    nlohmann::json o = {{"name", r.layout.labels[i]}, {"kind", ParameterKindName(r.layout.KindOf(i))},
                        {"measured", static_cast<bool>(r.measured[i])},
                        {"determined", static_cast<bool>(r.measured[i])},
                        {"value", r.measured[i] ? Num(r.estimate[i]) : nullptr},
                        {"sigma", r.measured[i] ? Num(r.sigma[i]) : nullptr}, {"verdict", VerdictOf(r, ctx, i, k)}};
    if (r.layout.IsLinkError(i) && ctx.tolerance.size()) o["tolerance"] = Num(ctx.tolerance[i]);
    if (!r.measured[i] && r.layout.IsLinkError(i)) o["weak"] = WeakDirectionNote(r, i);
    params.push_back(o);
  }
  j["parameters"] = params;
  nlohmann::json combos = nlohmann::json::array();
  for (const EstimableCombination& c : r.combinations) {
    nlohmann::json terms = nlohmann::json::array();
    for (const auto& [i, coef] : c.terms) terms.push_back({{"parameter", r.layout.labels[i]}, {"coefficient", coef}});
    combos.push_back({{"description", c.Describe(r.layout.labels)}, {"terms", terms}, {"value", c.value}, {"sigma", c.sigma}});
  }
  j["combinations"] = combos;
  auto rms = [](const std::vector<ReprojectionRms>& v, const char* key) {
    nlohmann::json a = nlohmann::json::array();
    for (const ReprojectionRms& x : v) a.push_back({{key, x.name}, {"before", Num(x.before)}, {"after", Num(x.after)}});
    return a;
  };
  j["rms_per_camera"] = rms(r.rms_per_camera, "camera");
  j["rms_per_frame"] = rms(r.rms_per_frame, "frame");
  nlohmann::json down = nlohmann::json::array();
  for (const ObservationFlag& f : r.down_weighted)
    down.push_back({{"frame", data.FrameName(f.frame)}, {"camera", ctx.head->cameras()[f.camera].name}, {"tag", f.tag_id},
                    {"corner", f.corner}, {"residual_px", Num(f.residual)}});
  j["down_weighted"] = down;
  j["warnings"] = r.warnings;
  j["absorbed"] = r.absorbed;
  j["skipped"] = r.skipped;
  if (!r.reference.empty()) j["reference"] = r.reference;
  {
    nlohmann::json targets = nlohmann::json::array();
    auto pose = [](const Eigen::Isometry3d& t) {
      nlohmann::json rot = nlohmann::json::array();
      for (int i = 0; i < 3; ++i) rot.push_back({t.linear()(i, 0), t.linear()(i, 1), t.linear()(i, 2)});
      return nlohmann::json{{"rotation", rot}, {"translation_mm", {t.translation().x(), t.translation().y(), t.translation().z()}}};
    };
    for (size_t t = 0; t < r.targets.size(); ++t) {
      nlohmann::json e{{"name", r.targets[t].name}, {"placement", TargetPlacementName(r.targets[t].placement)}};
      if (r.targets[t].placement == TargetPlacement::kOnLink) e["link_from_target"] = pose(r.target_poses[t]);
      if (r.targets[t].placement == TargetPlacement::kStatic) e["base_from_target"] = pose(r.target_poses[t]);
      if (r.targets[t].placement == TargetPlacement::kFree) {
        nlohmann::json frames = nlohmann::json::array();
        for (const auto& [f, p] : r.free_target_poses[t]) frames.push_back({{"frame", data.FrameName(f)}, {"base_from_target", pose(p)}});
        e["frames"] = frames;
      }
      targets.push_back(e);
    }
    j["targets"] = targets;
  }
  nlohmann::json corr = nlohmann::json::array();
  for (int i = 0; i < r.correlation.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < r.correlation.cols(); ++c) row.push_back(Num(r.correlation(i, c)));
    corr.push_back(row);
  }
  j["correlation"] = corr;
  return j.dump(2) + "\n";
}

TruthComparison CompareWithTruth(const IdentificationResult& r, const Eigen::VectorXd& truth) {
  TruthComparison t;
  double sum = 0;
  for (int k = 0; k < truth.size(); ++k) {
    if (!r.measured[k] || !(r.sigma[k] > 0)) continue;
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
  for (size_t c = 0; c < r.combinations.size(); ++c) {
    const EstimableCombination& comb = r.combinations[c];
    TruthComparison::Line l;
    l.index = static_cast<int>(c);
    for (const auto& [i, coef] : comb.terms) l.truth += coef * truth[i];
    l.estimate = comb.value;
    l.sigma = comb.sigma;
    l.z = (l.estimate - l.truth) / l.sigma;
    t.combinations.push_back(l);
  }
  return t;
}

std::string FormatTruthComparison(const IdentificationResult& r, const CaptureData& data,
                                  const calib::GroundTruth& truth, const ReportContext& ctx) {
  const Head& head = *data.head;
  const TruthComparison t = CompareWithTruth(r, truth.link_errors);
  std::ostringstream os;
  char buf[256];
  os << "\nagainst the dataset's ground truth (measured link errors; z = (estimate - truth) / sigma):\n";
  size_t label_w = 14;
  for (const auto& l : t.lines) label_w = std::max(label_w, head.ErrorLabel(l.index).size());
  std::snprintf(buf, sizeof buf, " %12s %12s %12s %7s\n", "truth", "estimate", "sigma", "z");
  os << "  " << PadRight("parameter", label_w) << buf;
  for (const auto& l : t.lines) {
    const bool ang = DhIsAngular(l.index % 4);
    const double s = ang ? ctx.units.angle.radians : ctx.units.length.millimetres;
    std::snprintf(buf, sizeof buf, " %12.5g %12.5g %12.3g %7.2f ", l.truth / s, l.estimate / s, l.sigma / s, l.z);
    os << "  " << PadRight(head.ErrorLabel(l.index), label_w) << buf << (ang ? ctx.units.angle.name : ctx.units.length.name)
       << "\n";
  }
  std::snprintf(buf, sizeof buf, "  %d of %zu within 3 sigma; max |z| %.2f, rms z %.2f\n", t.within_3_sigma,
                t.lines.size(), t.max_abs_z, t.rms_z);
  os << buf;
  for (const auto& l : t.combinations) {
    std::snprintf(buf, sizeof buf, " z %+.2f (internal units)\n", l.z);
    os << "  " << PadRight(r.combinations[l.index].Describe(r.layout.labels), 60) << buf;
  }
  return os.str();
}

}  // namespace avs


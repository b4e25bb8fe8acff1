#include "calib/folds.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "calib/identify_input.h"

namespace avs {

namespace {

// The one place that reads an IdentificationResult here: per parameter, estimate and σ (NaN
// where not measured: the result's σ is NaN there).
struct Measured {
  std::vector<std::string> labels;
  Eigen::VectorXd estimate, sigma;
};
// The target correction δ is relative to each fit's own start pose (solvePnP on its frames), so
// it is re-expressed against one reference start T₀: base_from_target = D(δ)·T₀, i.e.
// D(δ) = base_from_target·T₀⁻¹ (t its translation, ω its rotation's angle-axis vector).
Measured MeasuredOf(const IdentificationResult& r, const Eigen::Isometry3d& reference_start) {
  Measured m{r.layout.labels, r.estimate, r.sigma};
  const Eigen::Isometry3d d = r.base_from_target * reference_start.inverse();
  const Eigen::AngleAxisd aa(d.linear());
  const int t = r.layout.TargetOffset();
  if (t < 0) return m;  // no static first target (cross-validation compares a static board's pose)
  m.estimate.segment<3>(t) = d.translation();
  m.estimate.segment<3>(t + 3) = aa.angle() * aa.axis();
  for (int i = 0; i < m.sigma.size(); ++i)
    if (!std::isfinite(m.sigma[i])) m.sigma[i] = std::nan("");
  return m;
}

std::string UnitOf(const IdentifyLayout& layout, int i) {
  if (layout.IsLinkError(i)) return DhIsAngular(i % 4) ? "rad" : "mm";
  if (i < layout.IntrinsicsOffset(0)) {  // mounts and targets: (t; ω)
    const int j = i - layout.BlockStart(i);
    return j < 3 ? "mm" : "rad";
  }
  const int j = (i - layout.IntrinsicsOffset(0)) % kIntrinsicsSize;
  return j < 4 ? "px" : "";
}

}  // namespace

std::vector<std::vector<int>> FoldFrames(int frames, int k) {
  if (k < 2) throw IdentifyError("--folds: K must be at least 2");
  if (frames - (frames + k - 1) / k < 2)
    throw IdentifyError("--folds " + std::to_string(k) + ": " + std::to_string(frames) +
                        " frames leave too few to fit each fold");
  std::vector<std::vector<int>> out(k);
  for (int f = 0; f < frames; ++f) out[f % k].push_back(f);
  return out;
}

FoldsReport RunFolds(const CaptureData& data, const IdentifyOptions& options, int k, const IdentificationResult& full,
                     const ProgressFn& progress) {
  FoldsReport rep;
  rep.k = k;
  rep.fold_frames = FoldFrames(data.num_frames(), k);
  const Measured all = MeasuredOf(full, full.start_base_from_target);
  const int n = static_cast<int>(all.labels.size());
  std::vector<Measured> fold(k);
  for (int i = 0; i < k; ++i) {
    if (progress) progress(i, k);
    std::vector<int> keep;
    std::vector<bool> out(data.num_frames(), false);
    for (int f : rep.fold_frames[i]) out[f] = true;
    for (int f = 0; f < data.num_frames(); ++f)
      if (!out[f]) keep.push_back(f);
    const CaptureData sub = SelectFrames(data, keep);
    try {
      const IdentificationResult r = IdentifyHead(sub, options);
      rep.fold_converged.push_back(r.converged);
      if (!r.converged) rep.warnings.push_back("fold " + std::to_string(i + 1) + " did not converge: " + r.message);
      if (static_cast<int>(r.layout.labels.size()) != n) throw IdentifyError("the parameter layout differs");
      fold[i] = MeasuredOf(r, full.start_base_from_target);
      if (!r.converged) fold[i].sigma.setConstant(std::nan(""));
    } catch (const IdentifyError& e) {
      rep.fold_converged.push_back(false);
      rep.warnings.push_back("fold " + std::to_string(i + 1) + ": " + e.what());
      fold[i] = Measured{all.labels, Eigen::VectorXd::Constant(n, std::nan("")), Eigen::VectorXd::Constant(n, std::nan(""))};
    }
  }
  if (progress) progress(k, k);
  double sum_sq = 0;
  for (int p = 0; p < n; ++p) {
    if (!std::isfinite(all.sigma[p])) continue;
    FoldLine l;
    l.label = all.labels[p];
    l.unit = UnitOf(full.layout, p);
    l.angular = l.unit == "rad";
    l.estimate = all.estimate[p];
    l.sigma = all.sigma[p];
    double mean = 0;
    for (int i = 0; i < k; ++i) {
      const bool det = std::isfinite(fold[i].sigma[p]);
      l.folds.push_back(det ? fold[i].estimate[p] : std::nan(""));
      if (det) ++l.measured_folds, mean += fold[i].estimate[p];
    }
    l.ratio = l.spread = l.jackknife_sigma = std::nan("");
    if (l.measured_folds == k) {
      mean /= k;
      double ss = 0;
      double far = -1;
      for (int i = 0; i < k; ++i) {
        const double d = std::abs(l.folds[i] - mean);
        ss += d * d;
        if (d > far) far = d, l.farthest_fold = i;
      }
      l.spread = std::sqrt(ss / (k - 1));
      l.jackknife_sigma = l.spread * (k - 1) / std::sqrt(static_cast<double>(k));
      l.ratio = l.sigma > 0 ? l.jackknife_sigma / l.sigma : std::nan("");
      if (std::isfinite(l.ratio)) {
        sum_sq += l.ratio * l.ratio, ++rep.ratios;
        rep.max_ratio = std::max(rep.max_ratio, l.ratio);
      }
    }
    rep.lines.push_back(l);
  }
  rep.rms_ratio = rep.ratios ? std::sqrt(sum_sq / rep.ratios) : std::nan("");
  return rep;
}

std::string FoldsReport::Format() const {
  std::ostringstream s;
  char buf[256];
  s << "\n" << k << "-fold repeatability: identified on each " << k - 1 << " of " << k
    << " folds (frame f in fold f mod " << k << ")\n"
    << "  spread = sample sd of the " << k << " fold estimates; jackknife sigma = spread*(K-1)/sqrt(K);\n"
    << "  ratio = jackknife sigma / reported sigma, about 1 when the reported sigma is honest\n"
    << "  farthest = the fold (1..K) whose estimate is farthest from the folds' mean\n"
    << "  (one ratio scatters by about +-" << static_cast<int>(std::lround(100 / std::sqrt(2.0 * (k - 1))))
    << "%; > 1 everywhere: the sigma are optimistic). docs/validation.md derives it.\n";
  std::snprintf(buf, sizeof buf, "  %-22s %14s %12s %12s %12s %7s %8s  %s\n", "parameter", "estimate", "sigma", "spread",
                "jackknife", "ratio", "farthest", "unit");
  s << buf;
  for (const FoldLine& l : lines) {
    if (std::isfinite(l.ratio))
      std::snprintf(buf, sizeof buf, "  %-22s %14.6g %12.4g %12.4g %12.4g %7.2f %8d  %s\n", l.label.c_str(), l.estimate,
                    l.sigma, l.spread, l.jackknife_sigma, l.ratio, l.farthest_fold + 1, l.unit.c_str());
    else
      std::snprintf(buf, sizeof buf, "  %-22s %14.6g %12.4g  measured in %d of %d folds: no ratio  %s\n",
                    l.label.c_str(), l.estimate, l.sigma, l.measured_folds, k, l.unit.c_str());
    s << buf;
  }
  std::snprintf(buf, sizeof buf, "  ratios: %d, RMS %.2f, max %.2f\n", ratios, rms_ratio, max_ratio);
  s << buf;
  for (const std::string& w : warnings) s << "  warning: " << w << "\n";
  return s.str();
}

std::string FoldsReport::Json() const {
  using nlohmann::json;
  json ls = json::array();
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (const FoldLine& l : lines) {
    json f = json::array();
    for (double x : l.folds) f.push_back(num(x));
    ls.push_back({{"parameter", l.label}, {"unit", l.unit}, {"estimate", l.estimate}, {"sigma", l.sigma},
                  {"folds", f}, {"measured_folds", l.measured_folds}, {"spread", num(l.spread)},
                  {"jackknife_sigma", num(l.jackknife_sigma)}, {"ratio", num(l.ratio)},
                  {"farthest_fold", l.farthest_fold >= 0 ? json(l.farthest_fold + 1) : json(nullptr)}});
  }
  json j = {{"k", k}, {"fold_frames", fold_frames}, {"fold_converged", fold_converged}, {"lines", ls},
            {"ratios", ratios}, {"rms_ratio", num(rms_ratio)}, {"max_ratio", max_ratio}, {"warnings", warnings},
            {"expected_ratio", 1.0},
            {"rule", "jackknife sigma = spread*(K-1)/sqrt(K); ratio = jackknife sigma / reported sigma"}};
  return j.dump(2);
}

}  // namespace avs

#include "model/sweep_domain.h"

#include <stdexcept>

#include <cmath>

namespace avs {

const char* StudyPointKindName(StudyPointKind k) {
  switch (k) {
    case StudyPointKind::kImage: return "image";
    case StudyPointKind::kWorkspace: return "workspace";
    case StudyPointKind::kGaze: return "gaze";
  }
  return "?";
}

const char* ErrorMetricName(ErrorMetric m) {
  switch (m) {
    case ErrorMetric::kRelative: return "relative";
    case ErrorMetric::kAbsolute: return "absolute";
    case ErrorMetric::kWorkingDistance: return "working-distance";
  }
  return "?";
}

size_t SweepDomain::NumPoints() const {
  switch (point_kind) {
    case StudyPointKind::kImage: return image_points.size();
    case StudyPointKind::kWorkspace: return workspace_points.size();
    case StudyPointKind::kGaze: return gaze_distances.size();
  }
  return 0;
}

std::vector<double> SweepDomain::AxisValues(const SweepAxis& a) {
  std::vector<double> v;
  if (!(a.step > 0) || a.upper < a.lower) return {a.lower};
  const double n = std::floor((a.upper - a.lower) / a.step + 1e-9);
  // A tiny step (1e-300) made n unrepresentable as a long: the loop ran zero times and v.back()
  // read before the vector (issue 16). Callers check model/budget.h first; this bound is the
  // backstop.
  if (!(n < 1e8))
    throw std::invalid_argument("study axis '" + a.name + "': the step gives more than 10^8 values (docs/limits.md)");
  for (long k = 0; k <= static_cast<long>(n); ++k) v.push_back(a.lower + k * a.step);
  if (a.upper - v.back() > 1e-9 * std::max(1.0, std::abs(a.upper))) v.push_back(a.upper);
  return v;
}

size_t SweepDomain::NumConfigurations() const {
  if (kind == Kind::kPath) return static_cast<size_t>(std::max(1, path_steps));
  size_t n = 1;
  for (const SweepAxis& a : axes) n *= AxisValues(a).size();
  return n;
}

std::vector<std::vector<double>> SweepDomain::Grid() const {
  std::vector<std::vector<double>> g;
  for (const SweepAxis& a : axes) g.push_back(AxisValues(a));
  return g;
}

void SweepDomain::Configuration(size_t i, const std::vector<std::vector<double>>& grid,
                                Eigen::VectorXd* axis_values, Eigen::VectorXd* joints) const {
  axis_values->resize(static_cast<int>(axes.size()));
  if (kind == Kind::kPath) {
    const double t = path_steps > 1 ? static_cast<double>(i) / (path_steps - 1) : 0.0;
    for (size_t a = 0; a < axes.size(); ++a)
      (*axis_values)[a] = axes[a].lower + t * (axes[a].upper - axes[a].lower);
  } else {
    // Last axis fastest.
    size_t rest = i;
    for (int a = static_cast<int>(axes.size()) - 1; a >= 0; --a) {
      const std::vector<double>& values = grid[a];
      (*axis_values)[a] = values[rest % values.size()];
      rest /= values.size();
    }
  }
  joints->resize(base_joints.size());
  *joints = base_joints;
  for (size_t a = 0; a < axes.size(); ++a)
    for (const auto& [joint, coefficient] : axes[a].joints) (*joints)[joint] += coefficient * (*axis_values)[a];
}

}  // namespace avs

#include "model/sensitivity.h"

#include <algorithm>
#include <mutex>

#include "model/depth_error.h"
#include "model/parallel.h"

namespace avs {

namespace {

struct FeatureColumns {
  std::vector<int> part, parameter;
  std::vector<double> tolerance;
};

// g_f for every feature at the current gradient.
void Generators(const Eigen::Matrix3Xd& g, const TolerancePlan& plan, const FeatureColumns& f,
                Eigen::Matrix3Xd* out) {
  out->resize(3, static_cast<int>(f.part.size()));
  for (size_t k = 0; k < f.part.size(); ++k) {
    Eigen::Vector3d col = Eigen::Vector3d::Zero();
    for (int link : plan.parts[f.part[k]].links) col += g.col(4 * link + f.parameter[k]);
    out->col(static_cast<int>(k)) = col * f.tolerance[k];
  }
}

}  // namespace

SensitivityResult RankSensitivity(const Head& head, const SweepDomain& domain,
                                  const TolerancePlan& plan, int threads, const ProgressFn& progress) {
  FeatureColumns f;
  for (size_t p = 0; p < plan.parts.size(); ++p)
    for (int q = 0; q < 4; ++q)
      if (plan.parts[p].features[q].tolerance > 0) {
        f.part.push_back(static_cast<int>(p));
        f.parameter.push_back(q);
        f.tolerance.push_back(plan.parts[p].features[q].tolerance);
      }
  const int nf = static_cast<int>(f.part.size());
  const size_t n_img = domain.NumPoints();
  const size_t total = domain.NumConfigurations() * n_img;
  const auto grid = domain.Grid();
  threads = ResolveThreads(threads);

  struct Partial {
    double peak = -1;
    size_t argmax = 0;
    std::vector<double> alone, without;
  };
  std::vector<Partial> partial(threads);
  for (Partial& p : partial) p.alone.assign(nf, 0), p.without.assign(nf, 0);
  std::vector<DepthErrorWorkspace> ws;
  for (int t = 0; t < threads; ++t) ws.emplace_back(head);

  ParallelFor(
      total, threads, 256,
      [&](size_t begin, size_t end, int t) {
        Eigen::VectorXd axis, q;
        Eigen::Matrix3Xd gen;
        Partial& acc = partial[t];
        for (size_t i = begin; i < end; ++i) {
          domain.Configuration(i / n_img, grid, &axis, &q);
          Triangulation tri;
          if (NominalStudyPoint(head, domain, i % n_img, q, &ws[t], true, &tri) != PointStatus::kOk) continue;
          Generators(ws[t].gradient, plan, f, &gen);
          const Eigen::Vector3d e = gen.rowwise().sum();
          const double range = tri.point.norm();
          const double rel = e.norm() / range;
          // Ties go to the lower index so the result does not depend on threads.
          if (rel > acc.peak || (rel == acc.peak && i < acc.argmax)) acc.peak = rel, acc.argmax = i;
          for (int k = 0; k < nf; ++k) {
            acc.alone[k] = std::max(acc.alone[k], gen.col(k).norm() / range);
            acc.without[k] = std::max(acc.without[k], (e - gen.col(k)).norm() / range);
          }
        }
      },
      progress);

  SensitivityResult out;
  Partial all;
  all.alone.assign(nf, 0);
  all.without.assign(nf, 0);
  for (const Partial& p : partial) {
    if (p.peak > all.peak || (p.peak == all.peak && p.argmax < all.argmax)) all.peak = p.peak, all.argmax = p.argmax;
    for (int k = 0; k < nf; ++k) {
      all.alone[k] = std::max(all.alone[k], p.alone[k]);
      all.without[k] = std::max(all.without[k], p.without[k]);
    }
  }
  if (all.peak < 0) return out;
  out.max_relative = all.peak;
  out.argmax_configuration = all.argmax / n_img;
  out.argmax_point = all.argmax % n_img;
  // Shares at the peak.
  Eigen::VectorXd axis, q;
  domain.Configuration(out.argmax_configuration, grid, &axis, &q);
  Triangulation tri;
  NominalStudyPoint(head, domain, out.argmax_point, q, &ws[0], true, &tri);
  Eigen::Matrix3Xd gen;
  Generators(ws[0].gradient, plan, f, &gen);
  const Eigen::Vector3d e = gen.rowwise().sum();
  const Eigen::Vector3d dir = e.normalized();
  for (int k = 0; k < nf; ++k) {
    FeatureSensitivity s;
    s.part = f.part[k];
    s.parameter = f.parameter[k];
    s.tolerance = f.tolerance[k];
    s.share = gen.col(k).dot(dir) / tri.point.norm();
    s.alone = all.alone[k];
    s.without = all.without[k];
    out.ranking.push_back(s);
  }
  std::stable_sort(out.ranking.begin(), out.ranking.end(),
                   [](const FeatureSensitivity& a, const FeatureSensitivity& b) { return a.share > b.share; });
  return out;
}

}  // namespace avs

#include "model/sensitivity.h"

#include <algorithm>
#include <new>

#include "model/depth_error.h"
#include "model/parallel.h"

namespace avs {

namespace {

// g_f for every feature at the gradient g.
void Generators(const Eigen::Matrix3Xd& g, const TolerancePlan& plan, const std::vector<int>& part,
                const std::vector<int>& parameter, const std::vector<double>& tolerance, Eigen::Matrix3Xd* out) {
  out->resize(3, static_cast<int>(part.size()));
  for (size_t k = 0; k < part.size(); ++k) {
    Eigen::Vector3d col = Eigen::Vector3d::Zero();
    for (int link : plan.parts[part[k]].links) col += g.col(4 * link + parameter[k]);
    out->col(static_cast<int>(k)) = col * tolerance[k];
  }
}

}  // namespace

SensitivityRanking::SensitivityRanking(const TolerancePlan& plan, int threads) : plan_(&plan) {
  for (size_t p = 0; p < plan.parts.size(); ++p)
    for (int q = 0; q < 4; ++q)
      if (plan.parts[p].features[q].tolerance > 0) {
        part_.push_back(static_cast<int>(p));
        parameter_.push_back(q);
        tolerance_.push_back(plan.parts[p].features[q].tolerance);
      }
  partial_.resize(ResolveThreads(threads));
  // Per thread 2 × features doubles, rounded up to whole 64-byte lines.
  const size_t stride = (2 * part_.size() + 7) / 8 * 8;
  const size_t count = std::max<size_t>(1, stride * partial_.size());
  maxima_.reset(static_cast<double*>(::operator new(count * sizeof(double), std::align_val_t{64})));
  std::fill(maxima_.get(), maxima_.get() + count, 0.0);
  for (size_t t = 0; t < partial_.size(); ++t) {
    partial_[t].alone = maxima_.get() + t * stride;
    partial_[t].without = partial_[t].alone + part_.size();
  }
}

void SensitivityRanking::FreeAligned::operator()(double* p) const { ::operator delete(p, std::align_val_t{64}); }

void SensitivityRanking::Add(int thread, size_t i, const Eigen::Matrix3Xd& gradient, double range) {
  Partial& acc = partial_[thread];
  Generators(gradient, *plan_, part_, parameter_, tolerance_, &acc.generators);
  const Eigen::Matrix3Xd& gen = acc.generators;
  const Eigen::Vector3d e = gen.rowwise().sum();
  const double rel = e.norm() / range;
  // Ties go to the lower index so the result does not depend on threads.
  if (rel > acc.peak || (rel == acc.peak && i < acc.argmax)) acc.peak = rel, acc.argmax = i;
  // Written only when larger (the same maxima as std::max): the threads' partials are then
  // mostly read, so their neighbouring cache lines are not bounced between cores.
  for (size_t k = 0; k < part_.size(); ++k) {
    const double alone = gen.col(k).norm() / range, without = (e - gen.col(k)).norm() / range;
    if (alone > acc.alone[k]) acc.alone[k] = alone;
    if (without > acc.without[k]) acc.without[k] = without;
  }
}

SensitivityResult SensitivityRanking::Finish(const Head& head, const SweepDomain& domain) const {
  const int nf = static_cast<int>(part_.size());
  const size_t n_img = domain.NumPoints();
  SensitivityResult out;
  Partial all;
  std::vector<double> all_alone(nf, 0), all_without(nf, 0);
  all.alone = all_alone.data();
  all.without = all_without.data();
  for (const Partial& p : partial_) {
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
  domain.Configuration(out.argmax_configuration, domain.Grid(), &axis, &q);
  Triangulation tri;
  DepthErrorWorkspace ws(head);
  NominalStudyPoint(head, domain, out.argmax_point, q, &ws, true, &tri);
  Eigen::Matrix3Xd gen;
  Generators(ws.gradient, *plan_, part_, parameter_, tolerance_, &gen);
  const Eigen::Vector3d e = gen.rowwise().sum();
  const Eigen::Vector3d dir = e.normalized();
  for (int k = 0; k < nf; ++k) {
    FeatureSensitivity s;
    s.part = part_[k];
    s.parameter = parameter_[k];
    s.tolerance = tolerance_[k];
    s.share = gen.col(k).dot(dir) / tri.point.norm();
    s.alone = all.alone[k];
    s.without = all.without[k];
    out.ranking.push_back(s);
  }
  std::stable_sort(out.ranking.begin(), out.ranking.end(),
                   [](const FeatureSensitivity& a, const FeatureSensitivity& b) { return a.share > b.share; });
  return out;
}

SensitivityResult RankSensitivity(const Head& head, const SweepDomain& domain, const TolerancePlan& plan,
                                  int threads, const ProgressFn& progress) {
  SensitivityRanking ranking(plan, threads);
  SweepOptions o;  // no inputs: the sweep only visits P^N and G
  o.threads = threads;
  o.progress = progress;
  RunSweeps(head, domain, {}, o,
            [&](int thread, size_t index, const Triangulation& nominal, const Eigen::Matrix3Xd& gradient) {
              ranking.Add(thread, index, gradient, nominal.point.norm());
            });
  return ranking.Finish(head, domain);
}

std::vector<PlanStudy> StudyPlans(const Head& head, const SweepDomain& domain,
                                  const std::vector<const TolerancePlan*>& plans, const SweepOptions& options) {
  std::vector<SweepInput> inputs(plans.size());
  std::vector<SensitivityRanking> rankings;
  for (size_t p = 0; p < plans.size(); ++p) {
    inputs[p].fixed_errors = plans[p]->ToleranceVector(head);
    inputs[p].tolerances = inputs[p].fixed_errors;
    rankings.emplace_back(*plans[p], options.threads);
  }
  std::vector<SweepResult> sweeps = RunSweeps(
      head, domain, inputs, options,
      [&](int thread, size_t index, const Triangulation& nominal, const Eigen::Matrix3Xd& gradient) {
        for (SensitivityRanking& r : rankings) r.Add(thread, index, gradient, nominal.point.norm());
      });
  std::vector<PlanStudy> out(plans.size());
  for (size_t p = 0; p < plans.size(); ++p) {
    out[p].sweep = std::move(sweeps[p]);
    out[p].sensitivity = rankings[p].Finish(head, domain);
  }
  return out;
}

}  // namespace avs

#include "model/sweep.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "model/parallel.h"
#include "model/random.h"
#include "model/worst_case.h"

namespace avs {

namespace {

struct ThreadState {
  explicit ThreadState(const Head& head) : ws(head), true_ws(head) {}
  DepthErrorWorkspace ws, true_ws;
  Eigen::VectorXd axis_values, joints, errors, signs;
  Eigen::Matrix3Xd generators, extended;
  std::vector<double> samples;
};

double Percentile(std::vector<double>* v, double pct) {
  if (v->empty()) return 0;
  const double pos = pct / 100.0 * (v->size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  std::nth_element(v->begin(), v->begin() + lo, v->end());
  const double a = (*v)[lo];
  if (lo + 1 >= v->size()) return a;
  const double b = *std::min_element(v->begin() + lo + 1, v->end());
  return a + (pos - lo) * (b - a);
}

void Evaluate(const Head& head, const SweepDomain& domain, const SweepInput& in,
              const SweepOptions& opt, const std::vector<std::vector<double>>& grid, size_t index,
              ThreadState* st, ConfigurationRecord* rec) {
  const size_t n_img = domain.image_points.size();
  const size_t config = index / n_img, image = index % n_img;
  rec->configuration = static_cast<uint32_t>(config);
  rec->image_point = static_cast<uint32_t>(image);
  domain.Configuration(config, grid, &st->axis_values, &st->joints);
  const Eigen::Vector2d& uv = domain.image_points[image];
  // The exact and eq20 models need the gradient only for worst signs, RSS and covariance.
  const bool need_gradient = opt.model == ErrorModel::kFirstOrder || in.tolerances.size() || in.covariance.size();
  const Triangulation nominal = NominalPointAndGradient(head, st->joints, uv, &st->ws, need_gradient);
  rec->status = nominal.status;
  if (nominal.status != TriangulationStatus::kOk) return;
  rec->nominal_point = nominal.point;
  const Eigen::Matrix3Xd& g = st->ws.gradient;
  auto error_of = [&](const Eigen::VectorXd& e) -> Eigen::Vector3d {
    if (opt.model == ErrorModel::kFirstOrder) return g * e;
    return PointWithErrors(head, st->joints, uv, e, opt.model, &st->ws).point - nominal.point;
  };
  if (in.fixed_errors.size()) rec->fixed_error = error_of(in.fixed_errors);
  if (in.true_head) {
    ForwardKinematics(*in.true_head, st->joints, nullptr, &st->true_ws.nominal);
    NominalViews(*in.true_head, st->true_ws.nominal, uv, &st->true_ws.views);
    const Triangulation real = Triangulate(st->true_ws.views.data(), in.true_head->num_cameras());
    rec->fixed_error = real.point - nominal.point;
  }
  if (in.tolerances.size()) {
    const Eigen::VectorXd& t = in.tolerances;
    st->generators = g * t.asDiagonal();
    rec->rss = st->generators.colwise().norm().norm();
    if (opt.worst) {
      const WorstSigns w = MaxNormOverSigns(st->generators, &st->signs);
      if (opt.model == ErrorModel::kFirstOrder) {
        rec->worst = w.norm;
      } else {
        st->errors = st->signs.cwiseProduct(t);
        rec->worst = error_of(st->errors).norm();
      }
    }
    if (opt.monte_carlo.samples > 0) {
      SplitMix64 rng(opt.monte_carlo.seed, config, image);
      st->samples.resize(opt.monte_carlo.samples);
      st->errors.resize(t.size());
      double sum = 0;
      for (int s = 0; s < opt.monte_carlo.samples; ++s) {
        for (int k = 0; k < t.size(); ++k) {
          st->errors[k] = opt.monte_carlo.distribution == MonteCarloOptions::Distribution::kUniform
                              ? rng.Uniform(-t[k], t[k])
                              : rng.Normal() * t[k] / 3.0;
        }
        const double e = error_of(st->errors).norm();
        st->samples[s] = e;
        sum += e;
      }
      rec->mc_mean = sum / opt.monte_carlo.samples;
      rec->mc_max = *std::max_element(st->samples.begin(), st->samples.end());
      rec->mc_percentile = Percentile(&st->samples, opt.monte_carlo.percentile);
    }
  }
  if (in.covariance.size()) {
    Eigen::Matrix3d c;
    if (in.covariance.rows() == g.cols()) {
      c = g * in.covariance * g.transpose();
    } else {
      // [G | ∂P/∂ξ_1 … ∂P/∂ξ_C]: the camera-pose corrections enter through the triangulation.
      st->extended.resize(3, in.covariance.cols());
      st->extended.leftCols(g.cols()) = g;
      for (int cam = 0; cam < head.num_cameras(); ++cam)
        st->extended.middleCols<6>(g.cols() + 6 * cam) = st->ws.triangulation_jacobians[cam];
      c = st->extended * in.covariance * st->extended.transpose();
    }
    rec->covariance_rms = std::sqrt(std::max(0.0, c.trace()));
  }
}

}  // namespace

ModeSummary Summarise(const SweepResult& r, double (*value)(const ConfigurationRecord&)) {
  ModeSummary s;
  s.present = true;
  std::vector<double> abs_v, rel_v;
  abs_v.reserve(r.valid);
  rel_v.reserve(r.valid);
  double best_abs = -1, best_rel = -1;
  for (size_t i = 0; i < r.records.size(); ++i) {
    const ConfigurationRecord& rec = r.records[i];
    if (rec.status != TriangulationStatus::kOk) continue;
    const double a = value(rec), rel = a / rec.Range();
    abs_v.push_back(a);
    rel_v.push_back(rel);
    if (a > best_abs) best_abs = a, s.argmax_abs = i;
    if (rel > best_rel) best_rel = rel, s.argmax_rel = i;
  }
  if (abs_v.empty()) return s;
  s.max_abs = best_abs;
  s.max_rel = best_rel;
  for (size_t i = 0; i < abs_v.size(); ++i) s.mean_abs += abs_v[i], s.mean_rel += rel_v[i];
  s.mean_abs /= abs_v.size();
  s.mean_rel /= rel_v.size();
  for (int p = 0; p < 4; ++p) {
    s.p_abs[p] = Percentile(&abs_v, kSummaryPercentiles[p]);
    s.p_rel[p] = Percentile(&rel_v, kSummaryPercentiles[p]);
  }
  return s;
}

SweepResult RunSweep(const Head& head, const SweepDomain& domain, const SweepInput& input,
                     const SweepOptions& options) {
  const int n = head.num_errors();
  if (input.fixed_errors.size() && input.fixed_errors.size() != n)
    throw std::invalid_argument("fixed error vector has the wrong size");
  if (input.tolerances.size() && input.tolerances.size() != n)
    throw std::invalid_argument("tolerance vector has the wrong size");
  const int nm = n + 6 * head.num_cameras();
  if (input.covariance.size() && !((input.covariance.rows() == n || input.covariance.rows() == nm) &&
                                   input.covariance.cols() == input.covariance.rows()))
    throw std::invalid_argument("covariance has the wrong size");
  if (domain.image_points.empty()) throw std::invalid_argument("the study has no image point");
  if (domain.base_joints.size() != head.num_joints())
    throw std::invalid_argument("the study's joint vector does not match the head");
  if (input.true_head && (input.true_head->num_links() != head.num_links() ||
                          input.true_head->num_cameras() != head.num_cameras() ||
                          input.true_head->num_joints() != head.num_joints()))
    throw std::invalid_argument("the real head does not have the nominal head's structure");

  SweepResult result;
  result.model = options.model;
  const size_t total = domain.NumConfigurations() * domain.image_points.size();
  result.records.resize(total);
  const std::vector<std::vector<double>> grid = domain.Grid();
  const int threads = ResolveThreads(options.threads);
  std::vector<ThreadState> states;
  states.reserve(threads);
  for (int t = 0; t < threads; ++t) states.emplace_back(head);
  ParallelFor(
      total, threads, 256,
      [&](size_t begin, size_t end, int thread) {
        for (size_t i = begin; i < end; ++i)
          Evaluate(head, domain, input, options, grid, i, &states[thread], &result.records[i]);
      },
      options.progress);

  for (const ConfigurationRecord& r : result.records) {
    switch (r.status) {
      case TriangulationStatus::kOk: ++result.valid; break;
      case TriangulationStatus::kBehindCamera: ++result.behind; break;
      case TriangulationStatus::kDegenerate: ++result.degenerate; break;
    }
  }
  if (input.fixed_errors.size() || input.true_head)
    result.fixed = Summarise(result, [](const ConfigurationRecord& r) { return r.fixed_error.norm(); });
  if (input.tolerances.size()) {
    if (options.worst) result.worst = Summarise(result, [](const ConfigurationRecord& r) { return r.worst; });
    result.rss = Summarise(result, [](const ConfigurationRecord& r) { return r.rss; });
    if (options.monte_carlo.samples > 0)
      result.monte_carlo = Summarise(result, [](const ConfigurationRecord& r) { return r.mc_percentile; });
  }
  if (input.covariance.size())
    result.covariance = Summarise(result, [](const ConfigurationRecord& r) { return r.covariance_rms; });
  return result;
}

}  // namespace avs

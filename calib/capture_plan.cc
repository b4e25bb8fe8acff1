#include "calib/capture_plan.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "calib/as_built.h"
#include "calib/identifiability.h"
#include <filesystem>

#include "model/io/input_error.h"
#include "model/io/input_file.h"
#include "model/io/parse_number.h"
#include "model/kinematics.h"
#include "model/random.h"
#include "model/statistics.h"

namespace avs::calib {

PlanScene SceneFromSimulation(const SimulationConfig& c) {
  PlanScene s;
  s.head = &c.head->head;
  s.target = c.target;
  s.base_from_target = c.base_from_target;
  s.intrinsics = c.cameras;
  s.visibility.min_tag_px = c.min_tag_px;
  s.visibility.max_tilt = c.max_tilt;
  s.min_tags = std::max(1, c.min_tags);
  s.name = c.path;
  return s;
}

Eigen::VectorXd NominalPoint(const PlanScene& scene, bool estimate_intrinsics) {
  const IdentifyLayout layout(*scene.head, estimate_intrinsics);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());
  if (estimate_intrinsics)
    for (int c = 0; c < layout.num_cameras; ++c) {
      const auto a = scene.intrinsics[c].ToArray();
      for (int k = 0; k < kIntrinsicsSize; ++k) x[layout.IntrinsicsOffset(c) + k] = a[k];
    }
  return x;
}

CaptureData PredictedObservations(const PlanScene& scene, const std::vector<Eigen::VectorXd>& joints,
                                  const Eigen::VectorXd& x, bool estimate_intrinsics, std::vector<int>* kept) {
  const Head& head = *scene.head;
  const IdentifyLayout layout(head, estimate_intrinsics);
  if (x.size() != layout.size()) throw std::invalid_argument("PredictedObservations: x has the wrong size");
  if (static_cast<int>(scene.intrinsics.size()) != head.num_cameras())
    throw std::invalid_argument("PredictedObservations: one set of intrinsics per camera is needed");
  CaptureData d;
  d.head = &head;
  d.intrinsics = scene.intrinsics;
  const Eigen::VectorXd errors = x.head(head.num_errors());
  std::vector<Eigen::Isometry3d> mounts;
  std::vector<CameraIntrinsics> lens = scene.intrinsics;
  for (int c = 0; c < head.num_cameras(); ++c) {
    mounts.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(x.data() + layout.MountOffset(c)));
    if (estimate_intrinsics)
      lens[c] = CameraIntrinsics::FromArray(x.data() + layout.IntrinsicsOffset(c), lens[c].width, lens[c].height);
  }
  const Eigen::Isometry3d base_from_target = PoseFromBlock(x.data() + layout.TargetOffset()) * scene.base_from_target;
  KinematicsData kin(head);
  std::vector<std::vector<int>> tags(head.num_cameras());
  std::vector<Eigen::Isometry3d> pose(head.num_cameras());
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].size() != head.num_joints()) throw std::invalid_argument("a candidate has the wrong number of joints");
    ForwardKinematics(head, joints[i], &errors, &kin);
    bool enough = true;
    for (int c = 0; c < head.num_cameras() && enough; ++c) {
      pose[c] = (BaseFromLink(kin, head.cameras()[c].link) * mounts[c]).inverse() * base_from_target;
      tags[c] = VisibleTags(scene.target, lens[c], pose[c], scene.visibility);
      enough = static_cast<int>(tags[c].size()) >= scene.min_tags;
    }
    if (!enough) continue;
    const int frame = d.num_frames();
    for (int c = 0; c < head.num_cameras(); ++c)
      for (int id : tags[c]) {
        const auto corners = *TagCorners(scene.target, id);
        for (int k = 0; k < 4; ++k) {
          CornerObservation o;
          o.frame = frame, o.camera = c, o.tag_id = id, o.corner = k, o.target_point = corners[k];
          o.pixel = Project(lens[c], pose[c] * corners[k]);
          d.observations.push_back(o);
        }
      }
    d.frame_joints.push_back(joints[i]);
    if (kept) kept->push_back(static_cast<int>(i));
  }
  return d;
}

CandidateInformation InformationOfCapture(const CaptureData& data, const Eigen::Isometry3d& base_from_target,
                                          const Eigen::VectorXd& x, const PlanNoise& noise, bool estimate_intrinsics) {
  const Head& head = *data.head;
  if (noise.joint_sigma.size() != head.num_joints() || !(noise.joint_sigma.array() > 0).all() || !(noise.pixel_sigma > 0))
    throw std::invalid_argument("the planner needs a positive pixel sigma and one positive sigma per joint reading");
  IdentifyOptions options;
  options.estimate_intrinsics = estimate_intrinsics;
  const IdentifyProblem p = BuildIdentifyProblemAt(data, options, base_from_target);
  CandidateInformation info;
  info.layout = p.layout;
  info.gauge_bound = GaugeBound(p.layout);
  info.noise = noise;
  if (x.size() != p.layout.size()) throw std::invalid_argument("InformationOfCapture: x has the wrong size");
  std::vector<std::vector<int>> by_frame(data.num_frames());
  for (size_t i = 0; i < data.observations.size(); ++i) by_frame[data.observations[i].frame].push_back(static_cast<int>(i));
  const Eigen::VectorXd dq = Eigen::VectorXd::Zero(head.num_joints());
  for (int f = 0; f < data.num_frames(); ++f) {
    if (by_frame[f].empty()) {
      ++info.rejected;
      continue;
    }
    info.frames.push_back(ComputeFrameInformation(p, f, by_frame[f], x, dq, noise.pixel_sigma, noise.joint_sigma));
    info.joints.push_back(data.frame_joints[f]);
    info.source.push_back(f);
    info.corners.push_back(static_cast<int>(by_frame[f].size()));
  }
  return info;
}

CandidateInformation EvaluateCandidates(const PlanScene& scene, const std::vector<Eigen::VectorXd>& joints,
                                        const PlanNoise& noise, bool estimate_intrinsics, const Eigen::VectorXd& x0,
                                        const ProgressFn& progress, int max_kept) {
  const Eigen::VectorXd x = x0.size() ? x0 : NominalPoint(scene, estimate_intrinsics);
  // In chunks, so that progress can be shown and memory stays bounded by one chunk's corners.
  CandidateInformation all;
  const size_t chunk = 256;
  for (size_t begin = 0; begin < joints.size() || begin == 0; begin += chunk) {
    const size_t end = std::min(joints.size(), begin + chunk);
    const std::vector<Eigen::VectorXd> part(joints.begin() + begin, joints.begin() + end);
    std::vector<int> kept;
    const CaptureData d = PredictedObservations(scene, part, x, estimate_intrinsics, &kept);
    CandidateInformation info = InformationOfCapture(d, scene.base_from_target, x, noise, estimate_intrinsics);
    if (begin == 0) {
      all.layout = info.layout, all.gauge_bound = info.gauge_bound, all.noise = info.noise;
    }
    all.rejected += static_cast<int>(part.size() - kept.size()) + info.rejected;
    for (int k = 0; k < info.size() && (max_kept <= 0 || all.size() < max_kept); ++k) {
      all.joints.push_back(info.joints[k]);
      all.source.push_back(static_cast<int>(begin) + kept[info.source[k]]);
      all.corners.push_back(info.corners[k]);
      all.frames.push_back(std::move(info.frames[k]));
    }
    if (progress) progress(end, joints.size());
    if (end == joints.size() || (max_kept > 0 && all.size() >= max_kept)) break;
  }
  return all;
}

std::vector<Eigen::VectorXd> RandomCandidates(const Head& head, int count, uint64_t seed) {
  if (count < 1) throw std::invalid_argument("at least one random candidate is needed");
  std::vector<Eigen::VectorXd> out(count, Eigen::VectorXd(head.num_joints()));
  for (int i = 0; i < count; ++i)
    for (int j = 0; j < head.num_joints(); ++j) {
      const Joint& joint = head.joints()[j];
      out[i][j] = joint.lower + (joint.upper - joint.lower) *
                                    CounterUniform(seed, {kStreamCandidates, static_cast<uint64_t>(i), static_cast<uint64_t>(j)});
    }
  return out;
}

std::vector<Eigen::VectorXd> GridCandidates(const Head& head, const std::vector<int>& levels) {
  Eigen::VectorXd lo(head.num_joints()), hi(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j) lo[j] = head.joints()[j].lower, hi[j] = head.joints()[j].upper;
  return GridCandidates(head, levels, lo, hi);
}

std::vector<Eigen::VectorXd> GridCandidates(const Head& head, const std::vector<int>& levels, const Eigen::VectorXd& lower,
                                            const Eigen::VectorXd& upper) {
  const int nj = head.num_joints();
  if (static_cast<int>(levels.size()) != nj) throw std::invalid_argument("one grid level count per joint is needed");
  long total = 1;
  for (int l : levels) {
    if (l < 1) throw std::invalid_argument("a grid needs at least 1 level per joint");
    total *= l;
    if (total > 10000000) throw std::invalid_argument("the grid has more than 10 million positions");
  }
  std::vector<Eigen::VectorXd> out;
  out.reserve(total);
  std::vector<int> idx(nj, 0);
  for (long n = 0; n < total; ++n) {
    Eigen::VectorXd q(nj);
    for (int j = 0; j < nj; ++j) {
      q[j] = levels[j] == 1 ? 0.5 * (lower[j] + upper[j]) : lower[j] + (upper[j] - lower[j]) * idx[j] / (levels[j] - 1);
    }
    out.push_back(q);
    for (int j = nj - 1; j >= 0; --j) {  // last joint fastest
      if (++idx[j] < levels[j]) break;
      idx[j] = 0;
    }
  }
  return out;
}

namespace {

bool Toleranced(double t) { return std::isfinite(t) && t > 0; }
// A tolerance of exactly 0 is a tolerance (avs check, calib/as_built.h): the design took the error
// as exactly 0, which no measurement can show, so a part holding it can FAIL but never PASS and no
// capture decides it. It is not a planning target (σ/0), but it is never "no tolerance".
bool ToleranceZero(double t) { return t == 0; }
constexpr const char* kToleranceZeroWhy = "tolerance 0 (the plan takes it as exactly 0, which no measurement can show: "
                                          "its part can FAIL, never PASS)";

Eigen::MatrixXd StackedFactor(const CandidateInformation& info, const std::vector<int>& frames) {
  const int n = info.layout.size();
  JacobianAccumulator acc(n);
  for (int f : frames)
    for (int k = 0; k < n; ++k) acc.NewRow() = info.frames[f].r.row(k);
  return acc.Finish();
}

std::string WeakNote(const CandidateInformation& info, const Estimability& est, int i) {
  IdentificationResult r;
  r.layout = info.layout;
  r.estimability = est;
  return WeakDirectionNote(r, i);
}

std::vector<int> AllFrames(const CandidateInformation& info) {
  std::vector<int> all(info.size());
  std::iota(all.begin(), all.end(), 0);
  return all;
}

}  // namespace

CapturePrediction PredictCapture(const CandidateInformation& info, const std::vector<int>& frames, const Head& head,
                                 const TolerancePlan* plan, const PlanOptions& options, const std::vector<int>& targets_in) {
  if (frames.empty()) throw std::invalid_argument("a capture needs at least one frame");
  const int n = info.layout.size(), nl = head.num_errors(), nq = head.num_joints();
  CapturePrediction out;
  out.frames = frames;
  out.k = TwoSidedNormalQuantile(options.confidence);
  const Eigen::VectorXd tol = plan ? plan->ToleranceVector(head) : Eigen::VectorXd::Zero(nl);
  const Estimability est = AnalyseEstimability(StackedFactor(info, frames), info.gauge_bound, options.rank_tolerance);

  // The noise model identify would build: redundancies of the variance components (UpdateNoise
  // on the predicted information; its σ updates are meaningless without residuals and dropped).
  WhitenedInformation wi;
  wi.r_factor = StackedFactor(info, frames);
  wi.joint_square = Eigen::VectorXd::Zero(nq);
  wi.joint_rows_per_joint = static_cast<int>(frames.size());
  for (int f : frames) {
    wi.frame_a.push_back(info.frames[f].a);
    wi.frame_x.push_back(info.frames[f].x);
    wi.pixel_rows += info.frames[f].pixel_rows;
    out.corners += info.corners[f];
  }
  wi.rows = wi.pixel_rows + nq * wi.joint_rows_per_joint;
  IdentifyOptions io;
  io.min_redundancy = options.min_redundancy;
  if (options.joint_noise_given) io.joint_noise = info.noise.joint_sigma;
  out.noise.pixel_sigma = info.noise.pixel_sigma;
  out.noise.joint_sigma = info.noise.joint_sigma;
  UpdateNoise(wi, est, io, &out.noise);
  out.noise.pixel_sigma = info.noise.pixel_sigma;
  out.noise.joint_sigma = info.noise.joint_sigma;
  out.trusted = out.noise.trusted;

  std::vector<int> unmeasured;
  for (int i = 0; i < nl; ++i) {
    ErrorPrediction e;
    e.index = i;
    e.label = head.ErrorLabel(i);
    e.tolerance = Toleranced(tol[i]) ? tol[i] : 0;
    double sigma = 0;
    e.measured = est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma);
    if (e.measured) {
      e.sigma = sigma;
      if (e.tolerance > 0) e.ratio = sigma / e.tolerance;
    } else {
      unmeasured.push_back(i);
      e.weak = WeakNote(info, est, i);
    }
    e.decidable = e.tolerance > 0 && e.measured && out.k * e.ratio < 1 && out.trusted;
    out.errors.push_back(e);
  }
  out.combinations = EstimableCombinations(est, unmeasured, Eigen::VectorXd::Zero(n));

  std::vector<int> targets = targets_in;
  if (targets.empty())
    for (int i = 0; i < nl; ++i)
      if (out.errors[i].tolerance > 0) targets.push_back(i);
  out.all_decidable = out.trusted && !targets.empty();
  for (int i : targets) {
    out.max_ratio = std::max(out.max_ratio, out.errors[i].ratio);
    out.all_decidable = out.all_decidable && out.errors[i].decidable;
  }
  if (!plan) return out;
  char buf[200];
  for (const PlanPart& part : plan->parts) {
    PartPrediction pp;
    pp.name = part.name;
    pp.decidable = out.trusted;
    std::vector<std::string> open;
    for (int link : part.links)
      for (int d = 0; d < 4; ++d) {
        const ErrorPrediction& e = out.errors[4 * link + d];
        if (ToleranceZero(tol[4 * link + d])) {
          pp.decidable = false;
          open.push_back(e.label + ": " + kToleranceZeroWhy);
          continue;
        }
        if (e.tolerance <= 0) continue;
        pp.worst_ratio = std::max(pp.worst_ratio, e.ratio);
        if (e.decidable || (!out.trusted && e.measured && out.k * e.ratio < 1)) continue;
        pp.decidable = false;
        if (!e.measured) {
          open.push_back(e.label + " not measured on its own, " + e.weak);
        } else {
          std::snprintf(buf, sizeof buf, "%s: sigma = %.3g x tol, a PASS needs < 1/k = %.3g x tol", e.label.c_str(), e.ratio,
                        1 / out.k);
          open.push_back(buf);
        }
      }
    if (!out.trusted) open.push_back("the noise model would not be trusted: " + out.noise.note);
    for (size_t k = 0; k < open.size(); ++k) pp.reason += (k ? "; " : "") + open[k];
    out.decidable_parts += pp.decidable;
    out.parts.push_back(pp);
  }
  return out;
}

Reach AnalyseReach(const CandidateInformation& info, const Eigen::VectorXd& tolerance, const PlanOptions& options) {
  if (info.size() == 0) throw std::invalid_argument("no candidate position lets every camera see the target");
  const int n = info.layout.size(), nl = 4 * info.layout.num_links;
  const Estimability est = AnalyseEstimability(StackedFactor(info, AllFrames(info)), info.gauge_bound, options.rank_tolerance);
  Reach r;
  r.best_sigma = Eigen::VectorXd::Constant(nl, NAN);
  for (int i = 0; i < nl; ++i) {
    double sigma = 0;
    const bool measured = est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma);
    if (measured) r.best_sigma[i] = sigma;
    if (i < tolerance.size() && ToleranceZero(tolerance[i])) {
      r.never.push_back(i);
      r.never_why.push_back(kToleranceZeroWhy);
      continue;
    }
    if (!(i < tolerance.size() && Toleranced(tolerance[i]))) continue;
    if (measured) {
      r.targets.push_back(i);
    } else {
      r.never.push_back(i);
      r.never_why.push_back(WeakNote(info, est, i));
    }
  }
  return r;
}

double MaxSigmaRatio(const CandidateInformation& info, const std::vector<int>& frames, const Eigen::VectorXd& tolerance,
                     const std::vector<int>& targets, const PlanOptions& options) {
  const int n = info.layout.size();
  const Estimability est = AnalyseEstimability(StackedFactor(info, frames), info.gauge_bound, options.rank_tolerance);
  double worst = 0;
  for (int i : targets) {
    double sigma = 0;
    if (!est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma)) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, sigma / tolerance[i]);
  }
  return worst;
}

namespace {

// The selection problem in the coordinates every candidate together determines: y = Qᵀ·D·x
// (D identify's column scale of all candidates, Q an orthonormal basis of the complement of
// their weak subspace). A_f = (r_f·T)ᵀ(r_f·T) and a_i = Tᵀe_i with T = D⁻¹Q, so that
// σ_i² = a_iᵀ(Σ A_f)⁻¹a_i exactly when a subset has the weak subspace of all candidates.
struct Reduced {
  int r = 0;
  std::vector<Eigen::MatrixXd> a_f;  // per candidate, r × r
  Eigen::MatrixXd a;                 // r × targets
  Eigen::VectorXd inv_tol2;          // per target
  double eps = 0;
};

Reduced MakeReduced(const CandidateInformation& info, const Eigen::VectorXd& tolerance, const std::vector<int>& targets,
                    const PlanOptions& options, double ridge) {
  const int n = info.layout.size();
  const Estimability est = AnalyseEstimability(StackedFactor(info, AllFrames(info)), info.gauge_bound, options.rank_tolerance);
  const int w = est.weak_dimension();
  Eigen::MatrixXd q;
  if (w > 0) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(est.weak);
    q = (qr.householderQ() * Eigen::MatrixXd::Identity(n, n)).rightCols(n - w);
  } else {
    q = Eigen::MatrixXd::Identity(n, n);
  }
  const Eigen::MatrixXd t = est.scale.cwiseInverse().asDiagonal() * q;
  Reduced red;
  red.r = n - w;
  double trace = 0;
  for (const FrameInformation& f : info.frames) {
    const Eigen::MatrixXd g = f.r * t;
    red.a_f.push_back(g.transpose() * g);
    trace += red.a_f.back().trace();
  }
  red.a.resize(red.r, targets.size());
  red.inv_tol2.resize(targets.size());
  for (size_t k = 0; k < targets.size(); ++k) {
    red.a.col(k) = t.row(targets[k]).transpose();
    red.inv_tol2[k] = 1.0 / (tolerance[targets[k]] * tolerance[targets[k]]);
  }
  red.eps = ridge * trace / (std::max(1, info.size()) * std::max(1, red.r));
  return red;
}

// g_i = a_iᵀ(M + εI)⁻¹a_i / tol_i² for every target; U = (M + εI)⁻¹·a when asked.
Eigen::VectorXd Ratios2(const Reduced& red, const Eigen::MatrixXd& m, Eigen::MatrixXd* u_out = nullptr) {
  Eigen::MatrixXd mm = m;
  mm.diagonal().array() += red.eps;
  const Eigen::LLT<Eigen::MatrixXd> llt(mm);
  if (llt.info() != Eigen::Success) return Eigen::VectorXd::Constant(red.a.cols(), std::numeric_limits<double>::infinity());
  Eigen::MatrixXd u = llt.solve(red.a);
  Eigen::VectorXd g = (red.a.cwiseProduct(u)).colwise().sum().transpose().cwiseProduct(red.inv_tol2);
  if (u_out) *u_out = std::move(u);
  return g;
}

double SmoothMax(const Eigen::VectorXd& g, double p) {
  const double gmax = g.maxCoeff();
  if (!(gmax > 0) || !std::isfinite(gmax)) return gmax;
  return gmax * std::pow((g / gmax).array().pow(p).sum(), 1 / p);
}

}  // namespace

Selection SelectFrames(const CandidateInformation& info, const Eigen::VectorXd& tolerance, const std::vector<int>& targets,
                       int n_frames, const PlanOptions& options, const SelectOptions& so) {
  const int c = info.size();
  if (n_frames < 1 || n_frames > c)
    throw std::invalid_argument("cannot choose " + std::to_string(n_frames) + " of " + std::to_string(c) + " candidates");
  if (targets.empty()) throw std::invalid_argument("nothing to plan for: no toleranced error can be measured");
  const Reduced red = MakeReduced(info, tolerance, targets, options, so.ridge);
  const int r = red.r;
  Selection sel;

  // Frank-Wolfe on the relaxation (top of the header).
  Eigen::VectorXd w = Eigen::VectorXd::Constant(c, static_cast<double>(n_frames) / c);
  Eigen::MatrixXd mw = Eigen::MatrixXd::Zero(r, r);
  for (int f = 0; f < c; ++f) mw += w[f] * red.a_f[f];
  double best_bound = 0;
  std::vector<int> order(c);
  Eigen::VectorXd h(c);
  Eigen::VectorXd g;
  for (int it = 0; it < so.iterations; ++it) {
    Eigen::MatrixXd u;
    g = Ratios2(red, mw, &u);
    const double phi = SmoothMax(g, so.p);
    const Eigen::VectorXd mu = (g / phi).array().pow(so.p - 1);
    const Eigen::MatrixXd b = u * (mu.cwiseProduct(red.inv_tol2)).asDiagonal() * u.transpose();
    for (int f = 0; f < c; ++f) h[f] = red.a_f[f].cwiseProduct(b).sum();  // −∂Φ/∂w_f
    std::iota(order.begin(), order.end(), 0);
    std::nth_element(order.begin(), order.begin() + (n_frames - 1), order.end(), [&](int x, int y) { return h[x] > h[y]; });
    Eigen::MatrixXd ms = Eigen::MatrixXd::Zero(r, r);
    double hs = 0;
    for (int k = 0; k < n_frames; ++k) ms += red.a_f[order[k]], hs += h[order[k]];
    const double smu = mu.sum();
    const double bound = mu.dot(g) / smu - (hs - w.dot(h)) / smu;
    best_bound = std::max(best_bound, bound);
    ++sel.iterations;
    // Exact line search on γ ∈ [0, 1] (golden section; M is linear in γ).
    double lo = 0, hi = 1;
    const double gr = 0.5 * (std::sqrt(5.0) - 1);
    auto phi_at = [&](double gamma) { return SmoothMax(Ratios2(red, (1 - gamma) * mw + gamma * ms), so.p); };
    double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo), f1 = phi_at(x1), f2 = phi_at(x2);
    for (int k = 0; k < 30; ++k) {
      if (f1 < f2) hi = x2, x2 = x1, f2 = f1, x1 = hi - gr * (hi - lo), f1 = phi_at(x1);
      else lo = x1, x1 = x2, f1 = f2, x2 = lo + gr * (hi - lo), f2 = phi_at(x2);
    }
    const double gamma = 0.5 * (lo + hi);
    if (!(phi_at(gamma) < phi)) break;  // no descent left along the Frank-Wolfe direction
    w *= 1 - gamma;
    for (int k = 0; k < n_frames; ++k) w[order[k]] += gamma;
    mw = (1 - gamma) * mw + gamma * ms;
    if (phi - phi_at(gamma) < 1e-7 * phi && phi - best_bound < 1e-3 * phi) break;
  }
  g = Ratios2(red, mw);
  sel.relaxed = std::sqrt(g.maxCoeff());
  sel.bound = std::sqrt(std::max(0.0, best_bound));

  // Rounding. Pool: the candidates with the largest relaxed weights.
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return w[x] > w[y]; });
  const int pool_size = std::min(c, std::max(3 * n_frames, n_frames + 20));
  std::vector<int> pool(order.begin(), order.begin() + pool_size);
  auto worst = [&](const Eigen::MatrixXd& m) { return Ratios2(red, m).maxCoeff(); };
  // (a) the N largest weights; (b) greedy over the pool. Keep the better, then 1-swaps.
  std::vector<int> top(pool.begin(), pool.begin() + n_frames);
  Eigen::MatrixXd m_top = Eigen::MatrixXd::Zero(r, r);
  for (int f : top) m_top += red.a_f[f];
  std::vector<int> greedy;
  std::vector<bool> in(c, false);
  Eigen::MatrixXd m_greedy = Eigen::MatrixXd::Zero(r, r);
  for (int k = 0; k < n_frames; ++k) {
    int best = -1;
    double best_v = std::numeric_limits<double>::infinity();
    for (int f : pool) {
      if (in[f]) continue;
      const double v = worst(m_greedy + red.a_f[f]);
      if (best < 0 || v < best_v) best = f, best_v = v;
    }
    in[best] = true;
    greedy.push_back(best);
    m_greedy += red.a_f[best];
  }
  std::vector<int> chosen = worst(m_top) <= worst(m_greedy) ? top : greedy;
  Eigen::MatrixXd m = worst(m_top) <= worst(m_greedy) ? m_top : m_greedy;
  std::fill(in.begin(), in.end(), false);
  for (int f : chosen) in[f] = true;
  double current = worst(m);
  for (int pass = 0; pass < so.swap_passes; ++pass) {
    bool improved = false;
    for (int k = 0; k < n_frames; ++k) {
      const Eigen::MatrixXd without = m - red.a_f[chosen[k]];
      int best = -1;
      double best_v = current;
      for (int f : pool) {
        if (in[f]) continue;
        const double v = worst(without + red.a_f[f]);
        if (v < best_v * (1 - 1e-9)) best = f, best_v = v;
      }
      if (best < 0) continue;
      in[chosen[k]] = false, in[best] = true;
      chosen[k] = best;
      m = without + red.a_f[best];
      current = best_v;
      improved = true;
    }
    if (!improved) break;
  }
  std::sort(chosen.begin(), chosen.end());
  sel.chosen = chosen;
  sel.achieved = MaxSigmaRatio(info, chosen, tolerance, targets, options);
  return sel;
}

SmallestCapture FindSmallestCapture(const CandidateInformation& info, const Head& head, const TolerancePlan& plan,
                                    const PlanOptions& options, const SelectOptions& so, const ProgressFn& progress) {
  const Eigen::VectorXd tol = plan.ToleranceVector(head);
  const Reach reach = AnalyseReach(info, tol, options);
  SmallestCapture out;
  const double k = TwoSidedNormalQuantile(options.confidence);
  std::ostringstream why;
  if (reach.targets.empty()) {
    out.why = "no toleranced error can be measured on its own from these candidates";
    return out;
  }
  const std::vector<int> all = AllFrames(info);
  const CapturePrediction best = PredictCapture(info, all, head, &plan, options, reach.targets);
  if (!best.all_decidable) {
    for (int i : reach.targets)
      if (!best.errors[i].decidable) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s: sigma = %.3g x tol with all %d candidates, a PASS needs < %.3g x tol; ",
                      best.errors[i].label.c_str(), best.errors[i].ratio, info.size(), 1 / k);
        why << buf;
      }
    if (!best.trusted) why << "the noise model would not be trusted: " << best.noise.note;
    out.why = why.str();
    return out;
  }
  out.possible = true;
  // Decidable(N): the plan for N decides every target. Doubling, then bisection; every bound
  // that stays above 1/k excludes that N and all smaller ones.
  auto decides = [&](int n, Selection* s) {
    *s = SelectFrames(info, tol, reach.targets, n, options, so);
    if (s->bound >= 1 / k) out.lower_bound = std::max(out.lower_bound, n + 1);
    if (!(s->achieved < 1 / k)) return false;
    return PredictCapture(info, s->chosen, head, &plan, options, reach.targets).all_decidable;
  };
  int lo = 0, hi = std::min(info.size(), 4);  // lo fails (0 always), hi to find
  Selection s;
  size_t steps = 0;
  while (!decides(hi, &s)) {
    if (progress) progress(++steps, 24);
    lo = hi;
    if (hi == info.size()) {  // the plan of every candidate is `all`: decided above
      s.chosen = all, s.achieved = best.max_ratio, s.bound = 0;
      break;
    }
    hi = std::min(info.size(), 2 * hi);
  }
  Selection at_hi = s;
  while (hi - lo > 1) {
    if (progress) progress(++steps, 24);
    const int mid = (lo + hi) / 2;
    if (decides(mid, &s)) hi = mid, at_hi = s;
    else lo = mid;
  }
  out.frames = hi;
  out.plan = at_hi;
  out.lower_bound = std::max(1, std::min(out.lower_bound, hi));
  return out;
}

std::vector<int> FarthestPointSubset(const CandidateInformation& info, const Head& head, int n) {
  const int c = info.size(), nj = head.num_joints();
  if (n < 1 || n > c) throw std::invalid_argument("cannot choose " + std::to_string(n) + " of " + std::to_string(c));
  Eigen::VectorXd scale(nj);
  for (int j = 0; j < nj; ++j) scale[j] = 1.0 / std::max(1e-12, head.joints()[j].upper - head.joints()[j].lower);
  int first = 0;
  for (int f = 0; f < c; ++f)
    if (info.corners[f] > info.corners[first]) first = f;
  std::vector<int> picked = {first};
  std::vector<double> dist(c, 1e300);
  while (static_cast<int>(picked.size()) < n) {
    const Eigen::VectorXd last = info.joints[picked.back()].cwiseProduct(scale);
    int best = -1;
    for (int f = 0; f < c; ++f) {
      dist[f] = std::min(dist[f], (info.joints[f].cwiseProduct(scale) - last).squaredNorm());
      if (best < 0 || dist[f] > dist[best]) best = f;
    }
    picked.push_back(best);
  }
  std::sort(picked.begin(), picked.end());
  return picked;
}

std::vector<Eigen::VectorXd> RegularGridPositions(const PlanScene& scene, int n) {
  const Head& head = *scene.head;
  const Eigen::VectorXd x = NominalPoint(scene, false);
  for (int k = 2; k <= 12; ++k) {
    std::vector<int> levels(head.num_joints(), k);
    for (int j = 0; j < head.num_joints(); ++j)
      if (head.joints()[j].upper - head.joints()[j].lower <= 0) levels[j] = 1;
    const std::vector<Eigen::VectorXd> grid = GridCandidates(head, levels);
    std::vector<int> kept;
    PredictedObservations(scene, grid, x, false, &kept);
    if (static_cast<int>(kept.size()) < n) continue;
    std::vector<Eigen::VectorXd> out;
    for (int i = 0; i < n; ++i) out.push_back(grid[kept[(static_cast<long>(i) * kept.size()) / n]]);
    return out;
  }
  throw std::runtime_error("even a grid of 12 positions per joint gives fewer than " + std::to_string(n) +
                           " positions the cameras see");
}

namespace {
double ToFile(const Joint& j, double v) { return j.type == JointType::kRevolute ? RadToDeg(v) : v; }
double FromFile(const Joint& j, double v) { return j.type == JointType::kRevolute ? DegToRad(v) : v; }
}  // namespace

std::string FormatJointList(const Head& head, const std::vector<Eigen::VectorXd>& joints, const std::string& comment) {
  std::ostringstream s;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) s << "# " << line << "\n";
  s << "# One frame per line; joint values in deg (revolute) and mm (prismatic).\n";
  s << "frame";
  for (const Joint& j : head.joints()) s << " " << j.name;
  s << "\n";
  for (size_t f = 0; f < joints.size(); ++f) {
    char id[32];
    std::snprintf(id, sizeof id, "f%03zu", f);
    s << id;
    for (int j = 0; j < head.num_joints(); ++j) s << " " << io::ExactNumber(ToFile(head.joints()[j], joints[f][j]));
    s << "\n";
  }
  return s.str();
}

std::vector<Eigen::VectorXd> ParseJointList(const std::string& text, const std::string& name, const Head& head) {
  std::istringstream in(text);
  std::vector<int> column;  // column k (after the frame id) holds joint column[k]
  std::vector<Eigen::VectorXd> out;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string t; words >> t;) w.push_back(t);
    if (w.empty()) continue;
    if (column.empty()) {
      if (w[0] != "frame")
        throw io::InputError(name, line_no, "", "expected the header line 'frame <joint names>' (e.g. 'frame" +
                                                    [&] { std::string n; for (const Joint& j : head.joints()) n += " " + j.name; return n; }() + "')");
      std::vector<bool> seen(head.num_joints(), false);
      for (size_t k = 1; k < w.size(); ++k) {
        const int j = head.FindJoint(w[k]);
        if (j < 0) throw io::InputError(name, line_no, w[k], "the head has no joint of this name");
        if (seen[j]) throw io::InputError(name, line_no, w[k], "listed twice");
        seen[j] = true;
        column.push_back(j);
      }
      for (int j = 0; j < head.num_joints(); ++j)
        if (!seen[j]) throw io::InputError(name, line_no, "", "joint '" + head.joints()[j].name + "' has no column");
      continue;
    }
    if (w.size() != column.size() + 1)
      throw io::InputError(name, line_no, "", "expected a frame id and " + std::to_string(column.size()) +
                                                  " joint values, got " + std::to_string(w.size()) + " fields");
    Eigen::VectorXd q(head.num_joints());
    for (size_t k = 0; k < column.size(); ++k) {
      const Joint& joint = head.joints()[column[k]];
      std::string why;
      const std::optional<double> v = io::ParseDouble(w[k + 1], &why);
      if (!v) throw io::InputError(name, line_no, joint.name, "expected a number (" + why + "), got '" + w[k + 1] + "'");
      q[column[k]] = FromFile(joint, *v);
      const double tol = 1e-9 * std::max(1.0, std::abs(joint.upper - joint.lower));
      if (q[column[k]] < joint.lower - tol || q[column[k]] > joint.upper + tol) {
        std::ostringstream m;
        m << "outside the joint's limits [" << ToFile(joint, joint.lower) << ", " << ToFile(joint, joint.upper) << "] "
          << (joint.type == JointType::kRevolute ? "deg" : "mm");
        throw io::InputError(name, line_no, joint.name, m.str());
      }
    }
    out.push_back(q);
  }
  if (column.empty()) throw io::InputError(name, line_no, "", "no header line 'frame <joint names>'");
  if (out.empty()) throw io::InputError(name, line_no, "", "no joint positions listed");
  return out;
}

std::vector<Eigen::VectorXd> LoadJointList(const std::string& path, const Head& head) {
  return ParseJointList(io::ReadInputFile(path), path, head);
}

std::string FormatSimulationSkeleton(const SimulationConfig& c, const std::string& head_path, const std::string& plan_path,
                                     const std::string& plan_name, const std::vector<Eigen::VectorXd>& joints,
                                     double encoder_noise_sigma, const std::string& out_dir, const std::string& description) {
  namespace fs = std::filesystem;
  const fs::path base = fs::absolute(out_dir.empty() ? "." : out_dir).lexically_normal();
  auto rel = [&](const std::string& p) { return fs::absolute(p).lexically_normal().lexically_relative(base).generic_string(); };
  auto num = [](double v) { return io::ExactNumber(v); };
  auto quoted = [](const std::string& t) {
    std::string q = "\"";
    for (char ch : t) q += (ch == '"' || ch == '\\') ? std::string("\\") + ch : std::string(1, ch);
    return q + "\"";
  };
  const Head& head = c.head->head;
  std::ostringstream s;
  s << "# Written by avs plan-capture: render it with\n#   avs simulate --sim_config=<this file> --seed=1 --out=<dataset>\n";
  s << "# Lengths in mm, angles in deg. The frames are the plan's joint positions, in order.\n";
  s << "description: " << quoted(description) << "\n";
  s << "units: {length: mm, angle: deg}\n";
  s << "head: " << quoted(rel(head_path)) << "\n";
  s << "target: " << quoted(rel(c.target_path)) << "\n";
  s << "as_built:\n  plan_file: " << quoted(rel(plan_path)) << "\n  plan: " << quoted(plan_name) << "\n";
  s << "  mount_rotation: " << num(RadToDeg(c.mount_rotation)) << "\n  mount_translation: " << num(c.mount_translation) << "\n";
  const Eigen::Matrix3d r = c.base_from_target.linear();
  s << "base_from_target:\n  rotation: {matrix: [";
  for (int i = 0; i < 3; ++i)
    s << (i ? ", " : "") << "[" << num(r(i, 0)) << ", " << num(r(i, 1)) << ", " << num(r(i, 2)) << "]";
  const Eigen::Vector3d t = c.base_from_target.translation();
  s << "]}\n  translation: [" << num(t.x()) << ", " << num(t.y()) << ", " << num(t.z()) << "]\n";
  s << "cameras:\n";
  for (int cam = 0; cam < head.num_cameras(); ++cam) {
    const CameraIntrinsics& k = c.cameras[cam];
    s << "  - name: " << quoted(head.cameras()[cam].name) << "\n    image_size: [" << k.width << ", " << k.height << "]\n"
      << "    intrinsics: {fx: " << num(k.fx) << ", fy: " << num(k.fy) << ", cx: " << num(k.cx) << ", cy: " << num(k.cy)
      << ", k1: " << num(k.k1) << ", k2: " << num(k.k2) << ", p1: " << num(k.p1) << ", p2: " << num(k.p2)
      << ", k3: " << num(k.k3) << "}\n";
  }
  s << "frames: " << joints.size() << "\n";
  s << "# joints in the head's order:";
  for (const Joint& j : head.joints()) s << " " << j.name;
  s << "\njoints:\n";
  for (const Eigen::VectorXd& q : joints) {
    s << "  - [";
    for (int j = 0; j < head.num_joints(); ++j) s << (j ? ", " : "") << num(ToFile(head.joints()[j], q[j]));
    s << "]\n";
  }
  s << "encoder_noise_sigma: " << num(RadToDeg(encoder_noise_sigma)) << "\n";
  const RenderOptions& o = c.render;
  s << "render: {supersample: " << o.supersample << ", blur_sigma_px: " << num(o.blur_sigma_px) << ", noise_sigma: "
    << num(o.noise_sigma) << ", lighting: " << num(o.lighting) << ", black: " << num(o.black) << ", white: " << num(o.white)
    << ", background: " << num(o.background);
  s << "}\nimage: {format: " << c.image_format;
  if (c.image_format == "jpg") s << ", quality: " << c.jpeg_quality;
  s << "}\n";
  return s.str();
}

}  // namespace avs::calib

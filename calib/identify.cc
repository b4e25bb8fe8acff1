#include "calib/identify.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "model/kinematics.h"

namespace avs {

const char* LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kNone: return "none";
    case LossKind::kHuber: return "huber";
    case LossKind::kCauchy: return "cauchy";
  }
  return "?";
}

const char* GaugeModeName(GaugeMode mode) { return mode == GaugeMode::kFix ? "fix" : "prior"; }

bool IdentifyOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (loss != LossKind::kNone && !(loss_scale > 0)) return fail("loss_scale must be > 0 px");
  if (!(assumed_pixel_noise > 0)) return fail("assumed_pixel_noise must be > 0 px");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("rank_tolerance must be in (0, 1)");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (gauge == GaugeMode::kPrior) {
    if (link_error_tolerance.size() == 0) return fail("gauge 'prior' needs the link-error tolerances of a plan");
    if (!(link_error_tolerance.array() > 0).all()) return fail("gauge 'prior' needs every tolerance > 0");
  }
  return true;
}

IdentifyLayout::IdentifyLayout(const Head& head, bool estimate_intrinsics)
    : num_links(head.num_links()), num_cameras(head.num_cameras()), intrinsics(estimate_intrinsics) {
  for (int k = 0; k < head.num_errors(); ++k) labels.push_back(head.ErrorLabel(k));
  static const char* kPose[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (const Camera& c : head.cameras())
    for (const char* p : kPose) labels.push_back("mount[" + c.name + "]." + p);
  for (const char* p : kPose) labels.push_back(std::string("target.") + p);
  if (estimate_intrinsics) {
    static const char* kIntr[kIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
    for (const Camera& c : head.cameras())
      for (const char* p : kIntr) labels.push_back("intrinsics[" + c.name + "]." + p);
  }
}

namespace {

void CheckData(const CaptureData& data) {
  if (!data.head) throw IdentifyError("no head given");
  const Head& head = *data.head;
  if (static_cast<int>(data.intrinsics.size()) != head.num_cameras())
    throw IdentifyError("intrinsics: " + std::to_string(data.intrinsics.size()) + " given, the head has " +
                        std::to_string(head.num_cameras()) + " cameras");
  for (int f = 0; f < data.num_frames(); ++f)
    if (data.frame_joints[f].size() != head.num_joints())
      throw IdentifyError("frame " + data.FrameName(f) + ": " + std::to_string(data.frame_joints[f].size()) +
                          " joint values, the head has " + std::to_string(head.num_joints()));
  for (size_t i = 0; i < data.observations.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    if (o.frame < 0 || o.frame >= data.num_frames() || o.camera < 0 || o.camera >= head.num_cameras())
      throw IdentifyError("observation " + std::to_string(i) + ": frame or camera index out of range");
    if (!o.pixel.allFinite() || !o.target_point.allFinite())
      throw IdentifyError("observation " + std::to_string(i) + ": not a finite number");
  }
}

// Residual rows of every observation at parameters x, as analytic costs see them.
struct AnalysisCosts {
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;  // per observation, analytic
};

// The parameter blocks of observation o's residual, as pointers into x.
std::vector<double*> Blocks(const Head& head, const IdentifyLayout& layout, int camera, double* x,
                            double* fixed_intrinsics) {
  std::vector<double*> b;
  for (int link : head.chain(camera)) b.push_back(x + layout.LinkOffset(link));
  b.push_back(x + layout.MountOffset(camera));
  b.push_back(x + layout.TargetOffset());
  b.push_back(layout.intrinsics ? x + layout.IntrinsicsOffset(camera) : fixed_intrinsics);
  return b;
}

struct Evaluation {
  std::vector<Eigen::Vector2d> residuals;
  std::vector<bool> ok;
};

// Evaluates every residual at x; with `acc`, also folds their Jacobian rows (columns in layout
// order) for observations where include[i].
Evaluation EvaluateAll(const CaptureData& data, const IdentifyLayout& layout,
                       const std::vector<std::unique_ptr<ceres::CostFunction>>& costs, Eigen::VectorXd x,
                       std::vector<std::array<double, kIntrinsicsSize>> fixed_intrinsics,
                       JacobianAccumulator* acc, const std::vector<bool>* include) {
  const Head& head = *data.head;
  Evaluation e;
  e.residuals.resize(costs.size());
  e.ok.resize(costs.size());
  std::vector<double> jstore(2 * 64);
  for (size_t i = 0; i < costs.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    const std::vector<double*> blocks = Blocks(head, layout, o.camera, x.data(), fixed_intrinsics[o.camera].data());
    const std::vector<int32_t>& sizes = costs[i]->parameter_block_sizes();
    const bool want = acc && (!include || (*include)[i]);
    std::vector<std::vector<double>> jac(blocks.size());
    std::vector<double*> jp(blocks.size(), nullptr);
    if (want)
      for (size_t b = 0; b < blocks.size(); ++b) jac[b].resize(2 * sizes[b]), jp[b] = jac[b].data();
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    e.ok[i] = costs[i]->Evaluate(cb.data(), e.residuals[i].data(), want ? jp.data() : nullptr);
    if (!e.ok[i] || !want) continue;
    const int nb = static_cast<int>(blocks.size()) - (layout.intrinsics ? 0 : 1);
    for (int r = 0; r < 2; ++r) {
      auto row = acc->NewRow();
      for (int b = 0; b < nb; ++b) {
        const int offset = static_cast<int>(blocks[b] - x.data());
        for (int k = 0; k < sizes[b]; ++k) row[offset + k] = jac[b][r * sizes[b] + k];
      }
    }
  }
  return e;
}

// The pieces of a cluster-robust ("sandwich") covariance with the frames as clusters: H = ΣJᵀJ
// over the included corners, and per frame the score g_f = Σ_{corners of f} Jᵀr. Corners of one
// frame share its joint-reading errors (encoder noise) and often detection biases, so their
// residuals are not independent; treating frames as independent clusters stays honest then.
struct ClusterScores {
  Eigen::MatrixXd h;                    // n × n
  std::vector<Eigen::VectorXd> scores;  // per frame with corners, n each
};
ClusterScores FrameClusterScores(const CaptureData& data, const IdentifyLayout& layout,
                                 const std::vector<std::unique_ptr<ceres::CostFunction>>& costs,
                                 Eigen::VectorXd x, std::vector<std::array<double, kIntrinsicsSize>> fixed_intrinsics,
                                 const std::vector<bool>& include) {
  const Head& head = *data.head;
  const int n = layout.size();
  ClusterScores out;
  out.h = Eigen::MatrixXd::Zero(n, n);
  std::vector<Eigen::VectorXd> per_frame(data.num_frames(), Eigen::VectorXd::Zero(n));
  std::vector<bool> used(data.num_frames(), false);
  Eigen::MatrixXd row(2, n);
  for (size_t i = 0; i < costs.size(); ++i) {
    if (!include[i]) continue;
    const CornerObservation& o = data.observations[i];
    const std::vector<double*> blocks = Blocks(head, layout, o.camera, x.data(), fixed_intrinsics[o.camera].data());
    const std::vector<int32_t>& sizes = costs[i]->parameter_block_sizes();
    std::vector<std::vector<double>> jac(blocks.size());
    std::vector<double*> jp(blocks.size());
    for (size_t b = 0; b < blocks.size(); ++b) jac[b].resize(2 * sizes[b]), jp[b] = jac[b].data();
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    double residual[4];  // 2 used; room for any cost the compiler may speculate about
    if (!costs[i]->Evaluate(cb.data(), residual, jp.data())) continue;
    const Eigen::Vector2d r(residual[0], residual[1]);
    row.setZero();
    const int nb = static_cast<int>(blocks.size()) - (layout.intrinsics ? 0 : 1);
    for (int b = 0; b < nb; ++b) {
      const int offset = static_cast<int>(blocks[b] - x.data());
      for (int rr = 0; rr < 2; ++rr)
        for (int k = 0; k < sizes[b]; ++k) row(rr, offset + k) = jac[b][rr * sizes[b] + k];
    }
    out.h.noalias() += row.transpose() * row;
    per_frame[o.frame].noalias() += row.transpose() * r;
    used[o.frame] = true;
  }
  for (int f = 0; f < data.num_frames(); ++f)
    if (used[f]) out.scores.push_back(per_frame[f]);
  return out;
}

// r = (σ/tol) ⊙ x for one link's four errors.
class LinkPrior : public ceres::SizedCostFunction<4, 4> {
 public:
  explicit LinkPrior(const Eigen::Vector4d& weight) : weight_(weight) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    for (int k = 0; k < 4; ++k) r[k] = weight_[k] * p[0][k];
    if (j && j[0]) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> jm(j[0]);
      jm = weight_.asDiagonal();
    }
    return true;
  }

 private:
  Eigen::Vector4d weight_;
};

}  // namespace

Eigen::Isometry3d StartTargetPose(const CaptureData& data) {
  const Head& head = *data.head;
  std::map<std::pair<int, int>, std::vector<int>> views;
  for (size_t i = 0; i < data.observations.size(); ++i)
    views[{data.observations[i].frame, data.observations[i].camera}].push_back(static_cast<int>(i));
  const std::vector<int>* best = nullptr;
  std::pair<int, int> best_key;
  for (const auto& [key, idx] : views)
    if (!best || idx.size() > best->size()) best = &idx, best_key = key;
  if (!best || best->size() < 4) throw IdentifyError("no frame has 4 corners in one camera: the target's start pose cannot be found");
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int i : *best) {
    const CornerObservation& o = data.observations[i];
    object.emplace_back(o.target_point.x(), o.target_point.y(), o.target_point.z());
    image.emplace_back(o.pixel.x(), o.pixel.y());
  }
  const CameraIntrinsics& c = data.intrinsics[best_key.second];
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist = {c.k1, c.k2, c.p1, c.p2, c.k3};
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    throw IdentifyError("cv::solvePnP failed for frame " + data.FrameName(best_key.first) + ", camera '" +
                        head.cameras()[best_key.second].name + "'");
  Eigen::Isometry3d camera_from_target = Eigen::Isometry3d::Identity();
  camera_from_target.linear() = AngleAxisToMatrix(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
  camera_from_target.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  KinematicsData kin(head);
  ForwardKinematics(head, data.frame_joints[best_key.first], nullptr, &kin);
  return BaseFromCamera(head, kin, best_key.second) * camera_from_target;
}

namespace {
// Replaces the independent-noise covariance by the frame-cluster sandwich H⁻¹(Σ_f g_f g_fᵀ)H⁻¹
// · G/(G − 1) over the determined parameters, keeping every σ at least as large as the
// independent-noise one (so a data set whose frames really are independent loses nothing).
void ApplyFrameClusterCovariance(const CaptureData& data, const IdentifyLayout& layout,
                                 const std::vector<std::unique_ptr<ceres::CostFunction>>& costs,
                                 const Eigen::VectorXd& x,
                                 const std::vector<std::array<double, kIntrinsicsSize>>& fixed_intrinsics,
                                 const std::vector<bool>& inlier, IdentificationResult* res) {
  const int n = layout.size();
  std::vector<int> free;
  for (int i = 0; i < n; ++i)
    if (res->determined[i]) free.push_back(i);
  const int k = static_cast<int>(free.size());
  const ClusterScores cs = FrameClusterScores(data, layout, costs, x, fixed_intrinsics, inlier);
  const int g = static_cast<int>(cs.scores.size());
  if (g <= k) {
    res->warnings.push_back("only " + std::to_string(g) + " frames for " + std::to_string(k) +
                            " parameters: the covariance assumes independent corners (likely optimistic)");
    return;
  }
  Eigen::MatrixXd h(k, k), meat = Eigen::MatrixXd::Zero(k, k);
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b) h(a, b) = cs.h(free[a], free[b]);
  for (const Eigen::VectorXd& s : cs.scores) {
    Eigen::VectorXd sf(k);
    for (int a = 0; a < k; ++a) sf[a] = s[free[a]];
    meat.noalias() += sf * sf.transpose();
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(h);
  if (ldlt.info() != Eigen::Success) return;
  const Eigen::MatrixXd hinv = ldlt.solve(Eigen::MatrixXd::Identity(k, k));
  Eigen::MatrixXd sandwich = hinv * meat * hinv * (static_cast<double>(g) / (g - 1));
  // σ = max(cluster-robust, independent); correlations from the cluster-robust matrix.
  Eigen::VectorXd scale(k);
  for (int a = 0; a < k; ++a) {
    const double robust = std::sqrt(std::max(0.0, sandwich(a, a)));
    const double independent = res->sigma[free[a]];
    const double sigma = std::max(robust, std::isfinite(independent) ? independent : 0.0);
    scale[a] = robust > 0 ? sigma / robust : 0;
  }
  sandwich = scale.asDiagonal() * sandwich * scale.asDiagonal();
  res->covariance.setZero();
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b) res->covariance(free[a], free[b]) = sandwich(a, b);
  res->correlation.setZero();
  for (int a = 0; a < k; ++a) {
    res->sigma[free[a]] = std::sqrt(sandwich(a, a));
    for (int b = 0; b < k; ++b)
      if (sandwich(a, a) > 0 && sandwich(b, b) > 0)
        res->correlation(free[a], free[b]) = sandwich(a, b) / std::sqrt(sandwich(a, a) * sandwich(b, b));
  }
  res->covariance_method = "cluster-robust over " + std::to_string(g) +
                           " frames (corners of a frame share its joint-reading and detection errors), "
                           "never below the independent-noise estimate";
}
}  // namespace

IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw IdentifyError("identify options: " + why);
  CheckData(data);
  const Head& head = *data.head;
  IdentificationResult res;
  res.layout = IdentifyLayout(head, options.estimate_intrinsics);
  const IdentifyLayout& layout = res.layout;
  const int n = layout.size();
  const int m = static_cast<int>(data.observations.size());
  res.num_corners = m;

  // Coverage: every camera must see the target somewhere; report views with no tag.
  std::vector<std::vector<int>> per_view(data.num_frames(), std::vector<int>(head.num_cameras(), 0));
  for (const CornerObservation& o : data.observations) ++per_view[o.frame][o.camera];
  std::vector<int> per_camera(head.num_cameras(), 0);
  for (int f = 0; f < data.num_frames(); ++f)
    for (int c = 0; c < head.num_cameras(); ++c) {
      per_camera[c] += per_view[f][c];
      if (per_view[f][c] == 0)
        res.warnings.push_back("frame " + data.FrameName(f) + ": camera '" + head.cameras()[c].name + "' sees no tag");
    }
  for (int c = 0; c < head.num_cameras(); ++c)
    if (per_camera[c] == 0)
      throw IdentifyError("camera '" + head.cameras()[c].name + "' sees no tag in any frame: mount[" +
                          head.cameras()[c].name + "] cannot be determined");
  if (2 * m < n)
    throw IdentifyError(std::to_string(m) + " corners (" + std::to_string(2 * m) + " residuals) cannot determine " +
                        std::to_string(n) + " unknowns; add frames");

  // Start: nominal head, nominal mounts, the target from solvePnP.
  res.start_base_from_target = StartTargetPose(data);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<std::array<double, kIntrinsicsSize>> fixed_intr(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    fixed_intr[c] = data.intrinsics[c].ToArray();
    if (layout.intrinsics)
      for (int k = 0; k < kIntrinsicsSize; ++k) x[layout.IntrinsicsOffset(c) + k] = fixed_intr[c][k];
  }
  res.start = x;

  std::vector<CornerResidualData> rdata(m);
  std::vector<std::unique_ptr<ceres::CostFunction>> analytic(m);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    rdata[i].head = &head;
    rdata[i].camera = o.camera;
    rdata[i].joints = data.frame_joints[o.frame];
    rdata[i].start_base_point = res.start_base_from_target * o.target_point;
    rdata[i].pixel = o.pixel;
    analytic[i] = MakeCornerCost(JacobianKind::kAnalytic, rdata[i]);
  }
  std::vector<bool> prefer(n, false);
  for (int i = 0; i < n; ++i) prefer[i] = layout.IsLinkError(i);

  // Identifiability at the start, from the model and the views alone (pixels do not enter).
  {
    JacobianAccumulator acc(n);
    const Evaluation e = EvaluateAll(data, layout, analytic, x, fixed_intr, &acc, nullptr);
    for (int i = 0; i < m; ++i)
      if (!e.ok[i])
        throw IdentifyError("observation " + std::to_string(i) + " (frame " + data.FrameName(data.observations[i].frame) +
                            "): the start pose puts the corner behind the camera");
    res.before = AnalyseIdentifiability(acc.Finish(), prefer, options.rank_tolerance, options.assumed_pixel_noise, acc.rows());
  }
  std::vector<std::string> cannot;
  for (const NullDirection& d : res.before.null_directions)
    if (!layout.IsLinkError(d.resolved_by)) cannot.push_back(d.Describe(layout.labels));
  if (!cannot.empty()) {
    std::ostringstream s;
    s << "the data (" << data.num_frames() << " frames, " << m << " corners) cannot determine ";
    for (size_t i = 0; i < cannot.size(); ++i) s << (i ? "; " : "") << cannot[i];
    s << " — add frames that move the joints and show the target to every camera";
    throw IdentifyError(s.str());
  }

  // The Ceres problem: one block per physical quantity, pointing into x.
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  for (int l = 0; l < head.num_links(); ++l) problem.AddParameterBlock(x.data() + layout.LinkOffset(l), 4);
  for (int c = 0; c < head.num_cameras(); ++c) problem.AddParameterBlock(x.data() + layout.MountOffset(c), 6);
  problem.AddParameterBlock(x.data() + layout.TargetOffset(), 6);
  for (int c = 0; c < head.num_cameras(); ++c) {
    double* intr = layout.intrinsics ? x.data() + layout.IntrinsicsOffset(c) : fixed_intr[c].data();
    problem.AddParameterBlock(intr, kIntrinsicsSize);
    if (!layout.intrinsics) problem.SetParameterBlockConstant(intr);
  }
  ceres::LossFunction* loss = nullptr;
  if (options.loss == LossKind::kHuber) loss = new ceres::HuberLoss(options.loss_scale);
  if (options.loss == LossKind::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale);
  std::vector<ceres::ResidualBlockId> ids(m);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    ceres::CostFunction* cost = options.jacobian == JacobianKind::kAnalytic
                                    ? MakeCornerCost(JacobianKind::kAnalytic, rdata[i]).release()
                                    : MakeCornerCost(options.jacobian, rdata[i]).release();
    ids[i] = problem.AddResidualBlock(cost, loss, Blocks(head, layout, o.camera, x.data(), fixed_intr[o.camera].data()));
  }
  // Resolve the gauge.
  std::map<double*, std::vector<int>> fixed_in_block;
  std::map<double*, int> block_size;
  auto block_of = [&](int i, double** start, int* size) {
    if (layout.IsLinkError(i)) *start = x.data() + 4 * (i / 4), *size = 4;
    else if (i < layout.TargetOffset()) {
      const int c = (i - layout.MountOffset(0)) / 6;
      *start = x.data() + layout.MountOffset(c), *size = 6;
    } else if (i < layout.TargetOffset() + 6) *start = x.data() + layout.TargetOffset(), *size = 6;
    else {
      const int c = (i - layout.IntrinsicsOffset(0)) / kIntrinsicsSize;
      *start = x.data() + layout.IntrinsicsOffset(c), *size = kIntrinsicsSize;
    }
  };
  std::ostringstream gauge;
  if (options.gauge == GaugeMode::kPrior) {
    if (options.link_error_tolerance.size() != head.num_errors())
      throw IdentifyError("link_error_tolerance: " + std::to_string(options.link_error_tolerance.size()) +
                          " values, the head has " + std::to_string(head.num_errors()) + " link errors");
    for (int l = 0; l < head.num_links(); ++l) {
      const Eigen::Vector4d w = options.assumed_pixel_noise *
                                options.link_error_tolerance.segment<4>(4 * l).cwiseInverse();
      problem.AddResidualBlock(new LinkPrior(w), nullptr, x.data() + 4 * l);
    }
    gauge << "prior at the design tolerance on every link error (weight " << options.assumed_pixel_noise
          << " px per tolerance); the data cannot determine";
  } else {
    for (int i : res.before.resolved) {
      double* b;
      int size;
      block_of(i, &b, &size);
      fixed_in_block[b].push_back(static_cast<int>(x.data() + i - b));
      block_size[b] = size;
    }
    for (const auto& [b, idx] : fixed_in_block) {
      if (static_cast<int>(idx.size()) == block_size[b])
        problem.SetParameterBlockConstant(b);
      else
        problem.SetManifold(b, new ceres::SubsetManifold(block_size[b], idx));
    }
    gauge << "held at 0 (one per direction the data cannot determine)";
  }
  if (res.before.resolved.empty()) {
    gauge.str("");
    gauge << "nothing to resolve: every parameter is determined";
  } else {
    gauge << ":";
    for (int i : res.before.resolved) gauge << " " << layout.labels[i];
  }
  res.gauge_resolution = gauge.str();

  // Residuals before.
  const Evaluation before = EvaluateAll(data, layout, analytic, x, fixed_intr, nullptr, nullptr);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solve(so, &problem, &res.summary);
  res.converged = res.summary.termination_type == ceres::CONVERGENCE;
  res.cost_before = res.summary.initial_cost / std::max(1, m);
  res.cost_after = res.summary.final_cost / std::max(1, m);
  res.estimate = x;

  // Residuals after; down-weighted observations; residual σ from the inliers.
  const Evaluation after = EvaluateAll(data, layout, analytic, x, fixed_intr, nullptr, nullptr);
  std::vector<bool> inlier(m, true);
  double sum_in = 0, sum_all_b = 0, sum_all_a = 0;
  int n_in = 0;
  std::vector<ReprojectionRms> cams(head.num_cameras()), frames(data.num_frames());
  for (int c = 0; c < head.num_cameras(); ++c) cams[c].name = head.cameras()[c].name;
  for (int f = 0; f < data.num_frames(); ++f) frames[f].name = data.FrameName(f);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    const double rb = before.ok[i] ? before.residuals[i].squaredNorm() : NAN;
    const double ra = after.ok[i] ? after.residuals[i].squaredNorm() : NAN;
    sum_all_b += rb, sum_all_a += ra;
    for (ReprojectionRms* r : {&cams[o.camera], &frames[o.frame]}) r->corners++, r->before += rb, r->after += ra;
    if (options.loss != LossKind::kNone && !(std::sqrt(ra) <= options.loss_scale)) {
      inlier[i] = false;
      res.down_weighted.push_back({i, o.frame, o.camera, o.tag_id, o.corner, std::sqrt(ra)});
    } else {
      sum_in += ra, ++n_in;
    }
  }
  auto finish_rms = [](ReprojectionRms& r) {
    if (r.corners == 0) return;
    r.before = std::sqrt(r.before / (2 * r.corners));
    r.after = std::sqrt(r.after / (2 * r.corners));
  };
  for (auto& r : cams) finish_rms(r);
  for (auto& r : frames) finish_rms(r);
  res.rms_per_camera = cams;
  res.rms_per_frame = frames;
  res.rms_before = std::sqrt(sum_all_b / (2.0 * m));
  res.rms_after = std::sqrt(sum_all_a / (2.0 * m));
  const int n_free = n - static_cast<int>(res.before.resolved.size());
  res.residual_sigma = std::sqrt(sum_in / std::max(1, 2 * n_in - n_free));

  // Identified quantities.
  res.link_errors = x.head(head.num_errors());
  for (int c = 0; c < head.num_cameras(); ++c)
    res.link_from_camera.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(x.data() + layout.MountOffset(c)));
  res.base_from_target = PoseFromBlock(x.data() + layout.TargetOffset()) * res.start_base_from_target;
  for (int c = 0; c < head.num_cameras(); ++c)
    res.intrinsics.push_back(layout.intrinsics ? CameraIntrinsics::FromArray(x.data() + layout.IntrinsicsOffset(c),
                                                                             data.intrinsics[c].width, data.intrinsics[c].height)
                                               : data.intrinsics[c]);
  res.determined.assign(n, true);
  for (int i : res.before.resolved) res.determined[i] = false;
  res.sigma = Eigen::VectorXd::Constant(n, NAN);

  // Identifiability at the solution, from the inliers.
  {
    JacobianAccumulator acc(n);
    EvaluateAll(data, layout, analytic, x, fixed_intr, &acc, &inlier);
    res.after = AnalyseIdentifiability(acc.Finish(), prefer, options.rank_tolerance, res.residual_sigma, acc.rows());
  }

  // Covariance of the free parameters (Ceres, at the solution), scaled by σ².
  if (options.compute_covariance && res.summary.IsSolutionUsable()) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = options.num_threads;
    ceres::Covariance covariance(co);
    std::vector<const double*> blocks;
    std::vector<int> offsets, sizes;
    auto add = [&](double* b, int size) {
      if (problem.IsParameterBlockConstant(b)) return;
      blocks.push_back(b), offsets.push_back(static_cast<int>(b - x.data())), sizes.push_back(size);
    };
    for (int l = 0; l < head.num_links(); ++l) add(x.data() + 4 * l, 4);
    for (int c = 0; c < head.num_cameras(); ++c) add(x.data() + layout.MountOffset(c), 6);
    add(x.data() + layout.TargetOffset(), 6);
    if (layout.intrinsics)
      for (int c = 0; c < head.num_cameras(); ++c) add(x.data() + layout.IntrinsicsOffset(c), kIntrinsicsSize);
    if (covariance.Compute(blocks, &problem)) {
      int total = 0;
      for (int s : sizes) total += s;
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(total, total);
      covariance.GetCovarianceMatrix(blocks, c.data());
      res.covariance = Eigen::MatrixXd::Zero(n, n);
      int ri = 0;
      for (size_t a = 0; a < blocks.size(); ++a) {
        int ci = 0;
        for (size_t b = 0; b < blocks.size(); ++b) {
          res.covariance.block(offsets[a], offsets[b], sizes[a], sizes[b]) = c.block(ri, ci, sizes[a], sizes[b]);
          ci += sizes[b];
        }
        ri += sizes[a];
      }
      // In prior mode the prior is weighted for the assumed noise: exact when σ̂ ≈ σ_assumed.
      res.covariance *= res.residual_sigma * res.residual_sigma;
      for (int i = 0; i < n; ++i) {
        if (!res.determined[i]) {
          res.covariance.row(i).setZero();
          res.covariance.col(i).setZero();
        }
      }
      res.correlation = Eigen::MatrixXd::Zero(n, n);
      for (int i = 0; i < n; ++i) {
        if (!res.determined[i]) continue;
        res.sigma[i] = std::sqrt(std::max(0.0, res.covariance(i, i)));
        for (int j = 0; j < n; ++j)
          if (res.determined[j] && res.sigma[i] > 0)
            res.correlation(i, j) = res.covariance(i, j) / std::sqrt(res.covariance(i, i) * res.covariance(j, j));
      }
      if (options.gauge == GaugeMode::kFix) ApplyFrameClusterCovariance(data, layout, analytic, x, fixed_intr, inlier, &res);
    } else {
      res.warnings.push_back("the covariance could not be computed (Ceres: rank-deficient at the solution)");
    }
  }
  std::ostringstream msg;
  msg << (res.converged ? "converged" : "did not converge") << " after " << res.summary.iterations.size() - 1
      << " iterations (" << res.summary.message << "); reprojection RMS " << res.rms_before << " -> " << res.rms_after << " px";
  res.message = msg.str();
  (void)ids;
  return res;
}

}  // namespace avs

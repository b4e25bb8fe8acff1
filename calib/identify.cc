#include "calib/identify.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "calib/plausibility.h"
#include "model/kinematics.h"
#include "model/units.h"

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
  if (joint_noise.size() && !(joint_noise.array() > 0).all()) return fail("joint_noise: every value must be > 0");
  if (!(min_redundancy > 0)) return fail("min_redundancy must be > 0");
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

void CheckData(const CaptureData& data, const IdentifyOptions& options) {
  if (!data.head) throw IdentifyError("no head given");
  const Head& head = *data.head;
  if (head.num_joints() < 1) throw IdentifyError("the head has no joints: nothing moves the cameras between frames");
  if (static_cast<int>(data.intrinsics.size()) != head.num_cameras())
    throw IdentifyError("intrinsics: " + std::to_string(data.intrinsics.size()) + " given, the head has " +
                        std::to_string(head.num_cameras()) + " cameras");
  if (options.joint_noise.size() && options.joint_noise.size() != head.num_joints())
    throw IdentifyError("joint_noise: " + std::to_string(options.joint_noise.size()) + " values, the head has " +
                        std::to_string(head.num_joints()) + " joints");
  if (options.gauge == GaugeMode::kPrior && options.link_error_tolerance.size() != head.num_errors())
    throw IdentifyError("link_error_tolerance: " + std::to_string(options.link_error_tolerance.size()) +
                        " values, the head has " + std::to_string(head.num_errors()) + " link errors");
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

// The parameter blocks of a corner's residual, as pointers into x (and dq, its frame's offsets).
std::vector<double*> Blocks(const IdentifyProblem& p, int camera, double* x, double* dq) {
  std::vector<double*> b;
  for (int link : p.data->head->chain(camera)) b.push_back(x + p.layout.LinkOffset(link));
  b.push_back(x + p.layout.MountOffset(camera));
  b.push_back(x + p.layout.TargetOffset());
  b.push_back(p.layout.intrinsics ? x + p.layout.IntrinsicsOffset(camera)
                                  : const_cast<double*>(p.fixed_intrinsics[camera].data()));
  b.push_back(dq);
  return b;
}

// r = w ⊙ δq: the joint-reading prior of one frame, whitened (w = 1/σ_j).
class JointPrior : public ceres::CostFunction {
 public:
  explicit JointPrior(const Eigen::VectorXd& w) : w_(w) {
    set_num_residuals(static_cast<int>(w.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(w.size()));
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const int n = static_cast<int>(w_.size());
    for (int k = 0; k < n; ++k) r[k] = w_[k] * p[0][k];
    if (j && j[0]) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jm(j[0], n, n);
      jm = w_.asDiagonal();
    }
    return true;
  }

 private:
  Eigen::VectorXd w_;
};

std::vector<std::vector<int>> CornersByFrame(const CaptureData& data, const std::vector<bool>* include) {
  std::vector<std::vector<int>> by(data.num_frames());
  for (size_t i = 0; i < data.observations.size(); ++i)
    if (!include || (*include)[i]) by[data.observations[i].frame].push_back(static_cast<int>(i));
  return by;
}

// One re-weighted Ceres solve of x and dq (in place) with the gauge held by `resolved`.
SolverSummary Solve(const IdentifyProblem& p, const IdentifyOptions& options, const NoiseModel& noise,
                    const std::vector<int>& resolved, Eigen::VectorXd* xp, std::vector<Eigen::VectorXd>* dq) {
  const Head& head = *p.data->head;
  const IdentifyLayout& layout = p.layout;
  Eigen::VectorXd& x = *xp;
  std::vector<std::array<double, kIntrinsicsSize>> fixed = p.fixed_intrinsics;
  ceres::Problem problem;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int l = 0; l < head.num_links(); ++l) problem.AddParameterBlock(x.data() + layout.LinkOffset(l), 4);
  for (int c = 0; c < head.num_cameras(); ++c) problem.AddParameterBlock(x.data() + layout.MountOffset(c), 6);
  problem.AddParameterBlock(x.data() + layout.TargetOffset(), 6);
  std::vector<double*> intr(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    intr[c] = layout.intrinsics ? x.data() + layout.IntrinsicsOffset(c) : fixed[c].data();
    problem.AddParameterBlock(intr[c], kIntrinsicsSize);
    if (!layout.intrinsics) problem.SetParameterBlockConstant(intr[c]);
  }
  const double inv_var = 1.0 / (noise.pixel_sigma * noise.pixel_sigma);
  ceres::LossFunction* base = nullptr;
  if (options.loss == LossKind::kHuber) base = new ceres::HuberLoss(options.loss_scale);
  if (options.loss == LossKind::kCauchy) base = new ceres::CauchyLoss(options.loss_scale);
  // Whitening by the pixel σ: ρ(|r|²)/σ², the robust threshold staying in px.
  ceres::LossFunction* loss = new ceres::ScaledLoss(base, inv_var, ceres::TAKE_OWNERSHIP);
  const std::vector<std::vector<int>> by_frame = CornersByFrame(*p.data, nullptr);
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (by_frame[f].empty()) continue;
    double* q = (*dq)[f].data();
    problem.AddParameterBlock(q, head.num_joints());
    ordering->AddElementToGroup(q, 0);
    problem.AddResidualBlock(new JointPrior(noise.joint_sigma.cwiseInverse()), nullptr, q);
    for (int i : by_frame[f]) {
      std::vector<double*> blocks = Blocks(p, p.data->observations[i].camera, x.data(), q);
      if (!layout.intrinsics) blocks[blocks.size() - 2] = intr[p.data->observations[i].camera];
      problem.AddResidualBlock(MakeCornerCost(options.jacobian, p.corners[i]).release(), loss, blocks);
    }
  }
  for (int l = 0; l < head.num_links(); ++l) ordering->AddElementToGroup(x.data() + layout.LinkOffset(l), 1);
  for (int c = 0; c < head.num_cameras(); ++c) ordering->AddElementToGroup(x.data() + layout.MountOffset(c), 1);
  ordering->AddElementToGroup(x.data() + layout.TargetOffset(), 1);
  for (int c = 0; c < head.num_cameras(); ++c) ordering->AddElementToGroup(intr[c], 1);
  // The gauge: one parameter per null direction held at its current value.
  std::map<double*, std::vector<int>> held;
  std::map<double*, int> size_of;
  for (int i : resolved) {
    double* b;
    int size;
    if (layout.IsLinkError(i)) b = x.data() + 4 * (i / 4), size = 4;
    else if (i < layout.TargetOffset()) b = x.data() + layout.MountOffset((i - layout.MountOffset(0)) / 6), size = 6;
    else if (i < layout.TargetOffset() + 6) b = x.data() + layout.TargetOffset(), size = 6;
    else b = x.data() + layout.IntrinsicsOffset((i - layout.IntrinsicsOffset(0)) / kIntrinsicsSize), size = kIntrinsicsSize;
    held[b].push_back(static_cast<int>(x.data() + i - b));
    size_of[b] = size;
  }
  for (const auto& [b, idx] : held) {
    if (static_cast<int>(idx.size()) == size_of[b]) problem.SetParameterBlockConstant(b);
    else problem.SetManifold(b, new ceres::SubsetManifold(size_of[b], idx));
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering = ordering;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  SolverSummary out;
  out.iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  out.termination = summary.message;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.usable = summary.IsSolutionUsable();
  out.solves = 1;
  return out;
}

// Joint-noise start value for variance-component estimation: 0.01° or 0.01 mm.
Eigen::VectorXd DefaultJointSigma(const Head& head) {
  Eigen::VectorXd s(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j)
    s[j] = head.joints()[j].type == JointType::kRevolute ? DegToRad(0.01) : 0.01;
  return s;
}

}  // namespace

Eigen::VectorXd GaugeBound(const IdentifyLayout& layout) {
  Eigen::VectorXd b(layout.size());
  for (int i = 0; i < layout.size(); ++i) {
    if (layout.IsLinkError(i)) b[i] = DhIsAngular(i % 4) ? DegToRad(5) : 10;
    else if (i < layout.TargetOffset()) b[i] = (i - layout.MountOffset(0)) % 6 < 3 ? 20 : DegToRad(10);
    else if (i < layout.TargetOffset() + 6) b[i] = (i - layout.TargetOffset()) < 3 ? 200 : DegToRad(20);
    else b[i] = (i - layout.IntrinsicsOffset(0)) % kIntrinsicsSize < 4 ? 100 : 1;
  }
  return b;
}

IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw IdentifyError("identify options: " + why);
  CheckData(data, options);
  const Head& head = *data.head;
  std::vector<std::string> warnings;
  const int n = IdentifyLayout(head, options.estimate_intrinsics).size();
  const int m = static_cast<int>(data.observations.size());
  // Coverage: every camera must see the target somewhere; report views with no tag.
  std::vector<std::vector<int>> per_view(data.num_frames(), std::vector<int>(head.num_cameras(), 0));
  for (const CornerObservation& o : data.observations) ++per_view[o.frame][o.camera];
  std::vector<int> per_camera(head.num_cameras(), 0);
  for (int f = 0; f < data.num_frames(); ++f)
    for (int c = 0; c < head.num_cameras(); ++c) {
      per_camera[c] += per_view[f][c];
      if (per_view[f][c] == 0)
        warnings.push_back("frame " + data.FrameName(f) + ": camera '" + head.cameras()[c].name + "' sees no tag");
    }
  for (int c = 0; c < head.num_cameras(); ++c)
    if (per_camera[c] == 0)
      throw IdentifyError("camera '" + head.cameras()[c].name + "' sees no tag in any frame: mount[" +
                          head.cameras()[c].name + "] cannot be determined");
  if (2 * m < n)
    throw IdentifyError(std::to_string(m) + " corners (" + std::to_string(2 * m) + " residuals) cannot determine " +
                        std::to_string(n) + " unknowns; add frames");
  // Start: nominal head, nominal mounts, the target from solvePnP.
  IdentifyProblem p = BuildIdentifyProblemAt(data, options, StartTargetPose(data));
  p.warnings = std::move(warnings);
  return p;
}

IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const Eigen::Isometry3d& start_base_from_target) {
  const Head& head = *data.head;
  IdentifyProblem p;
  p.data = &data;
  p.layout = IdentifyLayout(head, options.estimate_intrinsics);
  const int n = p.layout.size();
  const int m = static_cast<int>(data.observations.size());
  p.start_base_from_target = start_base_from_target;
  p.start = Eigen::VectorXd::Zero(n);
  p.fixed_intrinsics.resize(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    p.fixed_intrinsics[c] = data.intrinsics[c].ToArray();
    if (p.layout.intrinsics)
      for (int k = 0; k < kIntrinsicsSize; ++k) p.start[p.layout.IntrinsicsOffset(c) + k] = p.fixed_intrinsics[c][k];
  }
  p.corners.resize(m);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    p.corners[i].head = &head;
    p.corners[i].camera = o.camera;
    p.corners[i].joints = data.frame_joints[o.frame];
    p.corners[i].start_base_point = p.start_base_from_target * o.target_point;
    p.corners[i].pixel = o.pixel;
  }
  return p;
}

CornerResiduals EvaluateCorners(const IdentifyProblem& p, const Eigen::VectorXd& x0, const std::vector<Eigen::VectorXd>& dq0) {
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  CornerResiduals e;
  const int m = static_cast<int>(p.corners.size());
  e.residuals.resize(m);
  e.ok.resize(m);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = p.data->observations[i];
    const std::vector<double*> blocks = Blocks(p, o.camera, x.data(), dq[o.frame].data());
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    e.ok[i] = EvaluateCornerAnalytic(p.corners[i], cb.data(), e.residuals[i].data(), nullptr);
  }
  return e;
}

FrameInformation ComputeFrameInformation(const IdentifyProblem& p, int f, const std::vector<int>& idx,
                                         const Eigen::VectorXd& x0, const Eigen::VectorXd& dq0, double pixel_sigma,
                                         const Eigen::VectorXd& joint_sigma) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints();
  Eigen::VectorXd x = x0, dq = dq0;
  FrameInformation out;
  // [J_q | J_g] of the frame's corners (whitened) over the prior rows [I/σ | 0], QR'd with the
  // δq columns first; the rows below the first nq of R are the frame's contribution to the
  // reduced (Schur-complement) system in square-root form, R_qq and R_qg what VCE needs.
  std::vector<std::vector<double>> jac;
  std::vector<double*> jp;
  const int rows = 2 * static_cast<int>(idx.size()) + nq;
  Eigen::MatrixXd mtx = Eigen::MatrixXd::Zero(rows, nq + n);
  int r = 0;
  for (int i : idx) {
    const CornerObservation& o = p.data->observations[i];
    const std::vector<double*> blocks = Blocks(p, o.camera, x.data(), dq.data());
    const int nb = static_cast<int>(blocks.size());
    jac.resize(nb);
    jp.assign(nb, nullptr);
    const int chain = static_cast<int>(head.chain(o.camera).size());
    std::vector<int> sizes(chain, 4);
    sizes.push_back(6), sizes.push_back(6), sizes.push_back(kIntrinsicsSize), sizes.push_back(nq);
    for (int b = 0; b < nb; ++b) jac[b].resize(2 * sizes[b]), jp[b] = jac[b].data();
    if (!p.layout.intrinsics) jp[nb - 2] = nullptr;
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    Eigen::Vector2d res;
    if (!EvaluateCornerAnalytic(p.corners[i], cb.data(), res.data(), jp.data()))
      throw IdentifyError("observation " + std::to_string(i) + " (frame " + p.data->FrameName(f) +
                          "): the corner is behind the camera");
    out.pixel_square += res.squaredNorm();
    for (int rr = 0; rr < 2; ++rr) {
      for (int k = 0; k < nq; ++k) mtx(r + rr, k) = jac[nb - 1][rr * nq + k] / pixel_sigma;
      for (int b = 0; b < nb - 1; ++b) {
        if (!jp[b]) continue;
        const int offset = static_cast<int>(blocks[b] - x.data());
        for (int k = 0; k < sizes[b]; ++k) mtx(r + rr, nq + offset + k) += jac[b][rr * sizes[b] + k] / pixel_sigma;
      }
    }
    r += 2;
  }
  for (int j = 0; j < nq; ++j) mtx(r + j, j) = 1.0 / joint_sigma[j];
  out.pixel_rows = 2 * static_cast<int>(idx.size());
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(mtx);
  const int top = std::min(rows, nq + n);
  Eigen::MatrixXd rf = Eigen::MatrixXd::Zero(nq + n, nq + n);
  rf.topRows(top) = qr.matrixQR().topRows(top).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd rqq = rf.topLeftCorner(nq, nq);
  out.a = rqq.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nq, nq));
  out.x = out.a * rf.topRightCorner(nq, n);
  out.r = rf.bottomRightCorner(n, n);
  return out;
}

WhitenedInformation ComputeWhitenedInformation(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                               const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                               const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints();
  WhitenedInformation info;
  info.joint_square = Eigen::VectorXd::Zero(nq);
  JacobianAccumulator acc(n);
  const std::vector<std::vector<int>> by_frame = CornersByFrame(*p.data, include);
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (by_frame[f].empty()) continue;
    FrameInformation fi = ComputeFrameInformation(p, f, by_frame[f], x, dq[f], pixel_sigma, joint_sigma);
    for (int j = 0; j < nq; ++j) info.joint_square[j] += dq[f][j] * dq[f][j];
    info.pixel_square += fi.pixel_square;
    info.pixel_rows += fi.pixel_rows;
    ++info.joint_rows_per_joint;
    info.frame_a.push_back(std::move(fi.a));
    info.frame_x.push_back(std::move(fi.x));
    for (int k = 0; k < n; ++k) acc.NewRow() = fi.r.row(k);
  }
  info.rows = info.pixel_rows + nq * info.joint_rows_per_joint;
  info.r_factor = acc.Finish();
  return info;
}

double UpdateNoise(const WhitenedInformation& info, const Estimability& est, const IdentifyOptions& options,
                   NoiseModel* noise) {
  const int nq = static_cast<int>(noise->joint_sigma.size());
  // tr(N⁻¹ N_prior_j) = Σ_f [(A Aᵀ)_jj + (X Σ Xᵀ)_jj] / σ_j², N⁻¹'s δq_f block being
  // R_qq⁻¹R_qq⁻ᵀ + X Σ Xᵀ (X = R_qq⁻¹R_qg, Σ the reduced system's pseudo-inverse).
  Eigen::VectorXd trace = Eigen::VectorXd::Zero(nq);
  for (size_t f = 0; f < info.frame_a.size(); ++f) {
    const Eigen::MatrixXd& a = info.frame_a[f];
    const Eigen::MatrixXd& xf = info.frame_x[f];
    const Eigen::MatrixXd xs = xf * est.covariance;
    for (int j = 0; j < nq; ++j) trace[j] += a.row(j).squaredNorm() + xs.row(j).dot(xf.row(j));
  }
  for (int j = 0; j < nq; ++j) trace[j] /= noise->joint_sigma[j] * noise->joint_sigma[j];
  const int frames = info.joint_rows_per_joint;
  noise->joint_redundancy = Eigen::VectorXd::Constant(nq, frames) - trace;
  // The total redundancy is rows − (frames·nq + rank); the priors take Σ_j (frames − trace_j).
  noise->pixel_redundancy = info.pixel_rows - (frames * nq + est.rank - trace.sum());
  double change = 0;
  noise->trusted = true;
  std::ostringstream note;
  if (!(noise->pixel_redundancy >= options.min_redundancy)) {
    noise->trusted = false;
    note << "the corners have a redundancy of " << noise->pixel_redundancy << ": the pixel sigma cannot be estimated; ";
  } else {
    const double s = std::sqrt(info.pixel_square / noise->pixel_redundancy);
    change = std::max(change, std::abs(s / noise->pixel_sigma - 1));
    noise->pixel_sigma = s;
  }
  noise->joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  for (int j = 0; j < nq; ++j) {
    if (!noise->joint_sigma_estimated[j]) continue;
    const double red = noise->joint_redundancy[j];
    // When the prior supplies most of the offsets' information (redundancy share below 15 %),
    // the reading noise is below what the data resolve: the estimate keeps shrinking towards 0
    // (the classic behaviour of variance components near 0), the covariance hardly changes, and
    // a larger true σ would have shown in the residuals. Its change then does not hold the loop.
    const bool unresolved = frames > 0 && red < 0.15 * frames;
    if (!unresolved && !(red >= options.min_redundancy)) {
      noise->trusted = false;
      note << "joint " << j << "'s reading sigma rests on a redundancy of " << red << " only (add frames or give --joint_noise); ";
      continue;
    }
    // Floor 1e-9 rad or mm: no detectable reading noise (keeps the prior weight finite).
    const double s = std::max(std::sqrt(info.joint_square[j] / std::max(red, 1e-3)), 1e-9);
    if (!unresolved) change = std::max(change, std::abs(s / noise->joint_sigma[j] - 1));
    noise->joint_sigma[j] = s;
  }
  noise->note = note.str();
  return change;
}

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

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Reprojection statistics: RMS before and after (all, per camera, per frame) and the corners the
// robust loss down-weights (|r| > loss_scale at the solution).
void Statistics(const IdentifyProblem& p, const IdentifyOptions& options, const CornerResiduals& before,
                const CornerResiduals& after, IdentificationResult* res, std::vector<bool>* inlier) {
  const CaptureData& data = *p.data;
  const Head& head = *data.head;
  const int m = static_cast<int>(p.corners.size());
  inlier->assign(m, true);
  res->down_weighted.clear();
  double sum_b = 0, sum_a = 0;
  std::vector<ReprojectionRms> cams(head.num_cameras()), frames(data.num_frames());
  for (int c = 0; c < head.num_cameras(); ++c) cams[c].name = head.cameras()[c].name;
  for (int f = 0; f < data.num_frames(); ++f) frames[f].name = data.FrameName(f);
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    const double rb = before.ok[i] ? before.residuals[i].squaredNorm() : NAN;
    const double ra = after.ok[i] ? after.residuals[i].squaredNorm() : NAN;
    sum_b += rb, sum_a += ra;
    for (ReprojectionRms* r : {&cams[o.camera], &frames[o.frame]}) r->corners++, r->before += rb, r->after += ra;
    if (!after.ok[i] || (options.loss != LossKind::kNone && !(std::sqrt(ra) <= options.loss_scale))) {
      (*inlier)[i] = false;
      res->down_weighted.push_back({i, o.frame, o.camera, o.tag_id, o.corner, std::sqrt(ra)});
    }
  }
  for (std::vector<ReprojectionRms>* v : {&cams, &frames})
    for (ReprojectionRms& r : *v)
      if (r.corners > 0) r.before = std::sqrt(r.before / (2 * r.corners)), r.after = std::sqrt(r.after / (2 * r.corners));
  res->rms_per_camera = cams;
  res->rms_per_frame = frames;
  res->rms_before = std::sqrt(sum_b / (2.0 * m));
  res->rms_after = std::sqrt(sum_a / (2.0 * m));
}

// kPrior: move x along the weak directions (only) to the representative of least
// Σ_links (x/tol)² (+ 1e-6·Σ_others (x/b)², so directions without link errors are defined too).
Eigen::VectorXd PriorGaugeRepresentative(const Estimability& e, const IdentifyLayout& layout,
                                         const Eigen::VectorXd& tolerance, const Eigen::VectorXd& x) {
  const int w = e.weak_dimension();
  if (w == 0) return x;
  const Eigen::MatrixXd dirs = e.scale.cwiseInverse().asDiagonal() * e.weak;  // n × w physical
  Eigen::VectorXd weight(layout.size());
  for (int i = 0; i < layout.size(); ++i)
    weight[i] = layout.IsLinkError(i) ? 1.0 / tolerance[i] : 1e-3 / e.gauge_bound[i];
  const Eigen::MatrixXd a = weight.asDiagonal() * dirs;
  const Eigen::VectorXd b = -weight.cwiseProduct(x);
  const Eigen::VectorXd step = a.colPivHouseholderQr().solve(b);
  return x + dirs * step;
}

}  // namespace

IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options) {
  const IdentifyProblem p = BuildIdentifyProblem(data, options);
  const Head& head = *data.head;
  IdentificationResult res;
  res.layout = p.layout;
  res.warnings = p.warnings;
  res.start = p.start;
  res.start_base_from_target = p.start_base_from_target;
  res.num_corners = static_cast<int>(p.corners.size());
  const IdentifyLayout& layout = res.layout;
  const int n = layout.size(), nq = head.num_joints();
  std::vector<bool> prefer(n, false);
  for (int i = 0; i < n; ++i) prefer[i] = layout.IsLinkError(i);

  NoiseModel& noise = res.noise;
  noise.pixel_sigma = options.assumed_pixel_noise;
  noise.joint_sigma = options.joint_noise.size() ? options.joint_noise : DefaultJointSigma(head);
  noise.joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  Eigen::VectorXd x = p.start;
  std::vector<Eigen::VectorXd> dq(data.num_frames(), Eigen::VectorXd::Zero(nq));

  // Identifiability at the start, from the model and the views alone (pixels do not enter): which
  // parameters the fix gauge holds, and whether anything but link errors is undetermined.
  auto t0 = std::chrono::steady_clock::now();
  {
    const WhitenedInformation info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, nullptr);
    res.before = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
  }
  std::vector<std::string> cannot;
  for (const NullDirection& d : res.before.null_directions)
    if (!layout.IsLinkError(d.resolved_by)) cannot.push_back(d.Describe(layout.labels));
  if (!cannot.empty()) {
    std::ostringstream s;
    s << "the data (" << data.num_frames() << " frames, " << p.corners.size() << " corners) cannot determine ";
    for (size_t i = 0; i < cannot.size(); ++i) s << (i ? "; " : "") << cannot[i];
    s << " — add frames that move the joints and show the target to every camera";
    throw IdentifyError(s.str());
  }
  res.analysis_seconds += Seconds(t0);

  const CornerResiduals before = EvaluateCorners(p, x, dq);
  // Solve, re-estimate the variance components, re-solve while they move by more than 2 %.
  const int max_solves = options.joint_noise.size() ? 3 : 8;
  std::vector<bool> inlier;
  WhitenedInformation info;
  Estimability est;
  const Eigen::VectorXd bound = GaugeBound(layout);
  for (int solve = 0;; ++solve) {
    t0 = std::chrono::steady_clock::now();
    const SolverSummary s = Solve(p, options, noise, res.before.resolved, &x, &dq);
    res.solve_seconds += Seconds(t0);
    if (solve == 0) res.summary = s;
    res.summary.iterations += solve ? s.iterations : 0;
    res.summary.termination = s.termination;
    res.summary.final_cost = s.final_cost;
    res.summary.converged = s.converged;
    res.summary.usable = s.usable;
    res.summary.solves = solve + 1;
    if (!s.usable) break;
    t0 = std::chrono::steady_clock::now();
    const CornerResiduals after = EvaluateCorners(p, x, dq);
    Statistics(p, options, before, after, &res, &inlier);
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    const double change = UpdateNoise(info, est, options, &noise);
    res.analysis_seconds += Seconds(t0);
    if (change < 0.02 || solve + 1 >= max_solves) {
      if (change >= 0.02)
        res.warnings.push_back("the variance components were still changing after " + std::to_string(solve + 1) + " solves");
      break;
    }
  }
  if (res.num_corners > 0 && res.down_weighted.size() > kDownWeightedShareWarning * res.num_corners) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%zu of %d corners (%.1f %%) are down-weighted by the robust loss (|r| > %g px), more than the %.0f %% "
                  "at which avs warns: the fit rests on the others; check the data for wrong tag ids, a board that "
                  "moved, or bad detections (the corners are listed in the report)",
                  res.down_weighted.size(), res.num_corners, 100.0 * res.down_weighted.size() / res.num_corners,
                  options.loss_scale, 100 * kDownWeightedShareWarning);
    res.warnings.push_back(buf);
  }
  res.converged = res.summary.converged;
  res.cost_before = res.summary.initial_cost / std::max<size_t>(1, p.corners.size());
  res.cost_after = res.summary.final_cost / std::max<size_t>(1, p.corners.size());
  res.joint_offsets = dq;

  res.sigma = Eigen::VectorXd::Constant(n, NAN);
  res.measured.assign(n, false);
  Eigen::VectorXd presented = x;
  if (res.summary.usable && options.compute_covariance) {
    // The covariance at the final variance components.
    t0 = std::chrono::steady_clock::now();
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    res.after = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
    res.estimability = est;
    res.covariance = est.covariance;
    std::vector<int> unmeasured_links;
    for (int i = 0; i < n; ++i) {
      double sigma = 0;
      res.measured[i] = est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma);
      if (res.measured[i]) res.sigma[i] = sigma;
      else if (layout.IsLinkError(i)) unmeasured_links.push_back(i);
    }
    res.combinations = EstimableCombinations(est, unmeasured_links, x);
    res.correlation = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (res.measured[i] && res.measured[j])
          res.correlation(i, j) = res.covariance(i, j) / (res.sigma[i] * res.sigma[j]);
    if (options.gauge == GaugeMode::kPrior) {
      presented = PriorGaugeRepresentative(est, layout, options.link_error_tolerance, x);
      // A measured value does not depend on the gauge (it moves by rounding only): keep it exact.
      for (int i = 0; i < n; ++i)
        if (res.measured[i]) presented[i] = x[i];
    }
    res.analysis_seconds += Seconds(t0);
    res.covariance_method = "errors in variables: per-frame joint-reading offsets with a prior, corners whitened by "
                            "the pixel sigma; (J'WJ)+ with the offsets eliminated";
    if (!noise.trusted) res.warnings.push_back("the noise model cannot be trusted: " + noise.note + "no PASS/FAIL");
  } else if (!res.summary.usable) {
    res.warnings.push_back("the solve produced no usable solution: no covariance");
  }
  res.residual_sigma = noise.pixel_sigma;

  std::ostringstream gauge;
  if (res.before.resolved.empty()) {
    gauge << "nothing to resolve: every parameter is determined";
  } else {
    gauge << (options.gauge == GaugeMode::kPrior
                  ? "prior gauge: solved with one parameter per null direction held, then moved along the weak directions to the least "
                    "tolerance-weighted norm; the data cannot determine:"
                  : "held at 0 (one per direction the data cannot determine):");
    for (int i : res.before.resolved) gauge << " " << layout.labels[i];
  }
  res.gauge_resolution = gauge.str();

  // Identified quantities, as presented.
  res.estimate = presented;
  res.link_errors = presented.head(head.num_errors());
  for (int c = 0; c < head.num_cameras(); ++c)
    res.link_from_camera.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(presented.data() + layout.MountOffset(c)));
  res.base_from_target = PoseFromBlock(presented.data() + layout.TargetOffset()) * res.start_base_from_target;
  for (int c = 0; c < head.num_cameras(); ++c)
    res.intrinsics.push_back(layout.intrinsics ? CameraIntrinsics::FromArray(presented.data() + layout.IntrinsicsOffset(c),
                                                                             data.intrinsics[c].width, data.intrinsics[c].height)
                                               : data.intrinsics[c]);
  for (std::string& w : calib::ImplausibleSizeWarnings(head, res.link_errors, res.link_from_camera, res.base_from_target))
    res.warnings.push_back(std::move(w));  // lengths 1000x off (issue 16; calib/plausibility.h)
  std::ostringstream msg;
  msg << (res.converged ? "converged" : "did not converge") << " after " << res.summary.iterations << " iterations in "
      << res.summary.solves << " re-weighted solve(s) (" << res.summary.termination << "); reprojection RMS "
      << res.rms_before << " -> " << res.rms_after << " px";
  res.message = msg.str();
  return res;
}

}  // namespace avs

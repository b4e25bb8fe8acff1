#include "calib/identify_cost.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>
#include <stdexcept>

#include "model/kinematics.h"

namespace avs {

const char* JacobianKindName(JacobianKind kind) {
  switch (kind) {
    case JacobianKind::kAnalytic: return "analytic";
    case JacobianKind::kAutodiff: return "autodiff";
    case JacobianKind::kNumeric: return "numeric";
  }
  return "?";
}

Eigen::Matrix3d AngleAxisToMatrix(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + Skew(w) + 0.5 * Skew(w) * Skew(w);
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

Eigen::Matrix3d SO3RightJacobian(const Eigen::Vector3d& w) {
  const double t2 = w.squaredNorm();
  const Eigen::Matrix3d k = Skew(w);
  double a, b;  // J_r = I − a·[ω]× + b·[ω]×²
  if (t2 < 1e-8) {
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    a = (1 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  return Eigen::Matrix3d::Identity() - a * k + b * k * k;
}

Eigen::Isometry3d PoseFromBlock(const double* block) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = AngleAxisToMatrix(Eigen::Vector3d(block[3], block[4], block[5]));
  d.translation() = Eigen::Vector3d(block[0], block[1], block[2]);
  return d;
}

std::vector<int> ResidualLinks(const Head& head, int sensor_link, int target_link, std::vector<bool>* on_sensor,
                               std::vector<bool>* on_target) {
  std::vector<int> links = head.ChainTo(sensor_link);
  const size_t ns = links.size();
  std::vector<int> tchain = head.ChainTo(target_link);
  // The chains share a prefix (a tree): the target's links past it follow the sensor chain.
  size_t shared = 0;
  while (shared < tchain.size() && shared < ns && tchain[shared] == links[shared]) ++shared;
  links.insert(links.end(), tchain.begin() + shared, tchain.end());
  if (on_sensor) {
    on_sensor->assign(links.size(), false);
    std::fill(on_sensor->begin(), on_sensor->begin() + ns, true);
  }
  if (on_target) {
    on_target->assign(links.size(), false);
    std::fill(on_target->begin(), on_target->begin() + shared, true);
    std::fill(on_target->begin() + ns, on_target->end(), true);
  }
  return links;
}

void ComputeArrangementFrames(const Head& head, int sensor_link, int target_link,
                              const Eigen::Isometry3d& link_from_target, const Eigen::VectorXd& joints,
                              double const* const* link_blocks, const double* dq, KinematicsData* kin,
                              ArrangementFrames* out) {
  out->links = ResidualLinks(head, sensor_link, target_link, &out->on_sensor, &out->on_target);
  for (size_t j = 0; j < out->links.size(); ++j) {
    const int link = out->links[j];
    DhParameters p = head.LinkParameters(link, joints);
    const double* e = link_blocks[j];
    p.theta += e[0], p.d += e[1], p.r += e[2], p.alpha += e[3];
    const int joint = head.links()[link].joint;
    if (joint >= 0 && dq) (head.joints()[joint].type == JointType::kRevolute ? p.theta : p.d) += dq[joint];
    const int parent = head.links()[link].parent;
    // Parents come first in the union (a chain, or the shared prefix and then the target's links).
    const Eigen::Isometry3d frame = parent < 0 ? DhTransform(p) : kin->base_from_link[parent] * DhTransform(p);
    SetLinkFrame(kin, link, p, frame);
  }
  out->base_from_sensor_link = BaseFromLink(*kin, sensor_link);
  out->base_from_target_frame =
      target_link < 0 ? Eigen::Isometry3d::Identity() : kin->base_from_link[target_link] * link_from_target;
}

namespace {

// The residual written once, templated on the scalar, for autodiff and numeric differences.
struct CornerFunctor {
  explicit CornerFunctor(CornerResidualData d) : data(std::move(d)) {
    links = ResidualLinks(*data.head, data.head->cameras()[data.camera].link, data.target_link);
  }

  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    using M4 = Eigen::Matrix<T, 4, 4>;
    const Head& head = *data.head;
    const int n = static_cast<int>(links.size());
    const T* dq = params[n + 3];
    std::vector<M4> frame(head.num_links(), M4::Identity());
    for (int j = 0; j < n; ++j) {
      const DhParameters p = head.LinkParameters(links[j], data.joints);
      const T* e = params[j];
      T theta = T(p.theta) + e[0], d = T(p.d) + e[1];
      const int joint = head.links()[links[j]].joint;
      if (joint >= 0) (head.joints()[joint].type == JointType::kRevolute ? theta : d) += dq[joint];
      const int parent = head.links()[links[j]].parent;
      const M4 a = DhMatrix<T>(theta, d, T(p.r) + e[2], T(p.alpha) + e[3]);
      frame[links[j]] = parent < 0 ? a : M4(frame[parent] * a);
    }
    const Camera& cam = head.cameras()[data.camera];
    const M4 base_from_end = cam.link < 0 ? M4::Identity() : frame[cam.link];
    const Eigen::Matrix4d mount0 = cam.link_from_camera.matrix();
    const M4 base_from_mount = base_from_end * mount0.cast<T>();
    // Target point in G: R(ω_t)·y + t_t; then into the base frame through T_bG.
    const T* tb = params[n + 1];
    const T y[3] = {T(data.start_base_point.x()), T(data.start_base_point.y()),
                    T(data.start_base_point.z())};
    T ry[3];
    ceres::AngleAxisRotatePoint(tb + 3, y, ry);
    Eigen::Matrix<T, 3, 1> pb(ry[0] + tb[0], ry[1] + tb[1], ry[2] + tb[2]);
    if (data.target_link >= 0) {
      const M4 g = frame[data.target_link] * data.link_from_target.matrix().cast<T>();
      pb = g.template topLeftCorner<3, 3>() * pb + g.template topRightCorner<3, 1>();
    }
    // Into the nominal-mount frame, then through D(δ_m)⁻¹.
    const Eigen::Matrix<T, 3, 3> r = base_from_mount.template topLeftCorner<3, 3>();
    const Eigen::Matrix<T, 3, 1> q = r.transpose() * (pb - base_from_mount.template topRightCorner<3, 1>());
    const T* mb = params[n];
    const T qm[3] = {q.x() - mb[0], q.y() - mb[1], q.z() - mb[2]};
    const T minus_w[3] = {-mb[3], -mb[4], -mb[5]};
    T pc[3];
    ceres::AngleAxisRotatePoint(minus_w, qm, pc);
    if (!(pc[2] > T(1e-9))) return false;
    const Eigen::Matrix<T, 2, 1> pix = ProjectPoint<T>(params[n + 2], Eigen::Matrix<T, 3, 1>(pc[0], pc[1], pc[2]));
    residuals[0] = pix.x() - T(data.pixel.x());
    residuals[1] = pix.y() - T(data.pixel.y());
    return true;
  }

  CornerResidualData data;
  std::vector<int> links;
};

// A corner's blocks (identify_cost.h's order) on a cost function.
void SetCornerBlocks(const CornerResidualData& data, std::vector<int32_t>* sizes) {
  const int n = CornerCostBlocks(data) - 4;
  for (int j = 0; j < n; ++j) sizes->push_back(kDhParameters);
  sizes->push_back(kPoseBlockSize);
  sizes->push_back(kPoseBlockSize);
  sizes->push_back(kIntrinsicsSize);
  sizes->push_back(data.head->num_joints());
}

class AnalyticCornerCost : public ceres::CostFunction {
 public:
  explicit AnalyticCornerCost(CornerResidualData d) : data_(std::move(d)) {
    set_num_residuals(2);
    SetCornerBlocks(data_, mutable_parameter_block_sizes());
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    return EvaluateCornerAnalytic(data_, params, residuals, jacobians);
  }

 private:
  CornerResidualData data_;
};

}  // namespace

void ComputeCornerView(const CornerResidualData& data, double const* const* params, bool jacobians, CornerView* v) {
  const Head& head = *data.head;
  const Camera& cam = head.cameras()[data.camera];
  // Exact perturbed kinematics of the union of both chains (only its links are filled in).
  ArrangementFrames& fr = v->frames;
  const int n = static_cast<int>(ResidualLinks(head, cam.link, data.target_link).size());
  const double* dq = params[n + 3];
  ComputeArrangementFrames(head, cam.link, data.target_link, data.link_from_target, data.joints, params, dq, &v->kin,
                           &fr);
  const Eigen::Isometry3d mount_correction = PoseFromBlock(params[n]);
  const Eigen::Isometry3d base_from_camera = fr.base_from_sensor_link * cam.link_from_camera * mount_correction;
  v->camera_from_base_rotation = base_from_camera.linear().transpose();
  v->camera_in_base = base_from_camera.translation();
  const double* tb = params[n + 1];
  const Eigen::Vector3d wt(tb[3], tb[4], tb[5]);
  v->target_rotation = AngleAxisToMatrix(wt);
  v->target_translation = Eigen::Vector3d(tb[0], tb[1], tb[2]);
  v->jacobians = jacobians;
  v->joint.resize(n);
  v->joint_column.resize(n);
  for (int j = 0; j < n; ++j) {
    const int joint = head.links()[fr.links[j]].joint;
    v->joint[j] = joint;
    v->joint_column[j] = joint >= 0 && head.joints()[joint].type == JointType::kRevolute ? kTheta : kD;
  }
  if (!jacobians) return;
  v->target_jl_t = SO3RightJacobian(wt).transpose();
  // The mount's ξ = (R(ω)ᵀ dt; J_r(ω) dω).
  const double* mb = params[n];
  v->mount_twist.setZero();
  v->mount_twist.topLeftCorner<3, 3>() = mount_correction.linear().transpose();
  v->mount_twist.bottomRightCorner<3, 3>() = SO3RightJacobian(Eigen::Vector3d(mb[3], mb[4], mb[5]));
  // The M1..M4 error twists at the current errors: through the camera's pose (sensor chain) and
  // the target's (target chain); a link on both has both (model/kinematics.h LinkErrorTwists).
  v->sensor_twists.resize(n);
  v->target_twists.resize(n);
  for (int j = 0; j < n; ++j) {
    const int link = fr.links[j];
    if (fr.on_sensor[j]) v->sensor_twists[j] = LinkErrorTwists(v->kin, link, base_from_camera);
    else v->sensor_twists[j].setZero();
    if (fr.on_target[j]) v->target_twists[j] = LinkErrorTwists(v->kin, link, fr.base_from_target_frame);
    else v->target_twists[j].setZero();
  }
}

bool EvaluateCornerInView(const CornerView& v, const CornerResidualData& data, const double* intrinsics,
                          double* residuals, double** jacobians) {
  const ArrangementFrames& fr = v.frames;
  const int n = static_cast<int>(fr.links.size());
  const Eigen::Vector3d ry = v.target_rotation * data.start_base_point;
  const Eigen::Vector3d pg = ry + v.target_translation;  // q, in G
  const bool on_link = data.target_link >= 0;
  const Eigen::Vector3d pb = on_link ? Eigen::Vector3d(fr.base_from_target_frame * pg) : pg;
  const Eigen::Matrix3d& rc_t = v.camera_from_base_rotation;
  const Eigen::Vector3d pc = rc_t * (pb - v.camera_in_base);
  if (!(pc.z() > 1e-9)) return false;
  Eigen::Matrix<double, 2, 3> d_point;
  Eigen::Matrix<double, 2, kIntrinsicsSize> d_intr;
  const bool want_intr = jacobians && jacobians[n + 2];
  const Eigen::Vector2d pix = ProjectWithJacobians(intrinsics, pc, &d_point, want_intr ? &d_intr : nullptr);
  residuals[0] = pix.x() - data.pixel.x();
  residuals[1] = pix.y() - data.pixel.y();
  if (!jacobians) return true;
  if (!v.jacobians) throw std::logic_error("EvaluateCornerInView: the view was computed without its Jacobian blocks");

  // d pixel / d camera twist (translation; rotation).
  Eigen::Matrix<double, 2, 6> d_twist;
  d_twist.leftCols<3>() = -d_point;
  d_twist.rightCols<3>() = d_point * Skew(pc);
  // d pixel / d point in G (a base target: G is the base), and / d twist of T_bG (in G).
  Eigen::Matrix<double, 2, 3> d_g = d_point * rc_t;
  if (on_link) d_g = d_g * fr.base_from_target_frame.linear();
  Eigen::Matrix<double, 2, 6> d_target_twist;
  d_target_twist.leftCols<3>() = d_g;
  d_target_twist.rightCols<3>() = -d_g * Skew(pg);

  // The link errors through the view's M1..M4 twist blocks. A joint offset moves every link its
  // joint drives by dθ (revolute) or dd (prismatic): the same columns.
  double* jq = jacobians[n + 3];
  const int nq = data.head->num_joints();
  if (jq) std::fill(jq, jq + 2 * nq, 0.0);
  for (int j = 0; j < n; ++j) {
    const int joint = v.joint[j];
    const bool want_q = jq && joint >= 0;
    if (!jacobians[j] && !want_q) continue;
    Eigen::Matrix<double, 2, 4> jl = Eigen::Matrix<double, 2, 4>::Zero();
    if (fr.on_sensor[j]) jl = d_twist * v.sensor_twists[j];
    if (fr.on_target[j]) jl += d_target_twist * v.target_twists[j];
    if (jacobians[j]) {
      Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> out(jacobians[j]);
      out = jl;
    }
    if (want_q)
      for (int r = 0; r < 2; ++r) jq[r * nq + joint] += jl(r, v.joint_column[j]);
  }
  if (jacobians[n]) {
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> jm(jacobians[n]);
    jm = d_twist * v.mount_twist;
  }
  if (jacobians[n + 1]) {
    // The target's correction moves q by dq = dt − [R(ω)y]× J_l(ω) dω.
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> jt(jacobians[n + 1]);
    jt.leftCols<3>() = d_g;
    jt.rightCols<3>() = -(d_g * Skew(ry)) * v.target_jl_t;
  }
  if (want_intr) {
    Eigen::Map<Eigen::Matrix<double, 2, kIntrinsicsSize, Eigen::RowMajor>> ji(jacobians[n + 2]);
    ji = d_intr;
  }
  return true;
}

bool EvaluateCornerAnalytic(const CornerResidualData& data, double const* const* params, double* residuals,
                            double** jacobians) {
  CornerView view(*data.head);
  bool any = false;
  if (jacobians)
    for (int k = 0; k < CornerCostBlocks(data); ++k) any |= jacobians[k] != nullptr;
  ComputeCornerView(data, params, any, &view);
  return EvaluateCornerInView(view, data, params[CornerCostBlocks(data) - 2], residuals, any ? jacobians : nullptr);
}

namespace {

template <typename Cost>
void AddBlocks(Cost* cost, const Head& head, int links) {
  for (int j = 0; j < links; ++j) cost->AddParameterBlock(kDhParameters);
  cost->AddParameterBlock(kPoseBlockSize);
  cost->AddParameterBlock(kPoseBlockSize);
  cost->AddParameterBlock(kIntrinsicsSize);
  cost->AddParameterBlock(head.num_joints());
  cost->SetNumResiduals(2);
}

}  // namespace

std::unique_ptr<ceres::CostFunction> MakeCornerCost(JacobianKind kind, CornerResidualData data) {
  if (!data.head) throw std::invalid_argument("MakeCornerCost: no head");
  const Head& head = *data.head;
  const int links = CornerCostBlocks(data) - 4;
  switch (kind) {
    case JacobianKind::kAnalytic:
      return std::make_unique<AnalyticCornerCost>(std::move(data));
    case JacobianKind::kAutodiff: {
      auto cost = std::make_unique<ceres::DynamicAutoDiffCostFunction<CornerFunctor, 8>>(
          new CornerFunctor(std::move(data)));
      AddBlocks(cost.get(), head, links);
      return cost;
    }
    case JacobianKind::kNumeric: {
      auto cost = std::make_unique<ceres::DynamicNumericDiffCostFunction<CornerFunctor, ceres::CENTRAL>>(
          new CornerFunctor(std::move(data)));
      AddBlocks(cost.get(), head, links);
      return cost;
    }
  }
  return nullptr;
}

}  // namespace avs

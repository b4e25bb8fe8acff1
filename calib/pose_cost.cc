#include "calib/pose_cost.h"

#include <ceres/ceres.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "model/kinematics.h"

namespace avs {

namespace {

Eigen::Isometry3d Corrected(const Eigen::Isometry3d& start, PoseCorrection side, const double* block) {
  const Eigen::Isometry3d d = PoseFromBlock(block);
  return side == PoseCorrection::kRight ? start * d : d * start;
}

// d(twist of the corrected frame) / d(pose block): (R(ω)ᵀ dt; J_r(ω) dω) for a right correction,
// carried from the parent frame into the frame itself by Ad(P₀⁻¹) for a left one.
Eigen::Matrix<double, 6, 6> BlockTwist(const Eigen::Isometry3d& start, PoseCorrection side, const double* block) {
  const Eigen::Vector3d w(block[3], block[4], block[5]);
  Eigen::Matrix<double, 6, 6> k = Eigen::Matrix<double, 6, 6>::Zero();
  k.topLeftCorner<3, 3>() = AngleAxisToMatrix(w).transpose();
  k.bottomRightCorner<3, 3>() = SO3RightJacobian(w);
  if (side == PoseCorrection::kLeft) return TwistAdjoint(start.inverse()) * k;
  return k;
}

// The frames one evaluation needs: the union chains through the identification's one place for
// the perturbed kinematics of a sensor's and a target's chains (identify_cost.h).
struct PoseFrames {
  ArrangementFrames chains;  // links in block order, which chain each is on
  Eigen::Isometry3d base_from_device, base_from_tool;
};

PoseFrames ComputeFrames(const PoseResidualData& data, double const* const* params, KinematicsData* kin) {
  const Head& head = *data.head;
  PoseFrames f;
  const int n = static_cast<int>(ResidualLinks(head, data.device_link, data.tool_link).size());
  ComputeArrangementFrames(head, data.device_link, data.tool_link, Eigen::Isometry3d::Identity(), data.joints, params,
                           params[n + 2], kin, &f.chains);
  f.base_from_device =
      f.chains.base_from_sensor_link * Corrected(data.parent_from_device, data.device_correction, params[n]);
  f.base_from_tool =
      f.chains.base_from_target_frame * Corrected(data.parent_from_tool, data.tool_correction, params[n + 1]);
  return f;
}

}  // namespace

std::vector<int> PoseCostLinks(const Head& head, int device_link, int tool_link) {
  return ResidualLinks(head, device_link, tool_link);
}

int PoseCostBlocks(const Head& head, int device_link, int tool_link) {
  return static_cast<int>(PoseCostLinks(head, device_link, tool_link).size()) + 3;
}

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  if (q.w() < 0) q.coeffs() *= -1;
  const double s = q.vec().norm(), w = q.w();
  // 2·atan2(s, w)/s, with its series 2/w·(1 − s²/(3w²)) where s is tiny (w ≈ 1 there).
  const double k = s < 1e-8 ? 2.0 / w * (1.0 - s * s / (3.0 * w * w)) : 2.0 * std::atan2(s, w) / s;
  return k * q.vec();
}

Eigen::Matrix3d SO3RightJacobianInverse(const Eigen::Vector3d& w) {
  const double t2 = w.squaredNorm();
  const Eigen::Matrix3d k = Skew(w);
  double c;  // J_r⁻¹ = I + ½[ω]× + c·[ω]×²
  if (t2 < 1e-6) {
    c = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0;
  } else {
    const double t = std::sqrt(t2);
    c = 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  }
  return Eigen::Matrix3d::Identity() + 0.5 * k + c * k * k;
}

Eigen::Matrix<double, 6, 6> TwistAdjoint(const Eigen::Isometry3d& t) {
  Eigen::Matrix<double, 6, 6> ad = Eigen::Matrix<double, 6, 6>::Zero();
  ad.topLeftCorner<3, 3>() = t.linear();
  ad.topRightCorner<3, 3>() = Skew(t.translation()) * t.linear();
  ad.bottomRightCorner<3, 3>() = t.linear();
  return ad;
}

Vector6d PoseError(const Eigen::Isometry3d& measured, const Eigen::Isometry3d& predicted) {
  const Eigen::Matrix3d rm_t = measured.linear().transpose();
  Vector6d e;
  e.head<3>() = rm_t * (predicted.translation() - measured.translation());
  e.tail<3>() = RotationLog(rm_t * predicted.linear());
  return e;
}

Eigen::Isometry3d PredictDeviceFromTool(const PoseResidualData& data, double const* const* params) {
  KinematicsData kin(*data.head);
  const PoseFrames f = ComputeFrames(data, params, &kin);
  return f.base_from_device.inverse() * f.base_from_tool;
}

void EvaluatePoseAnalytic(const PoseResidualData& data, double const* const* params, double* residuals,
                          double** jacobians) {
  const Head& head = *data.head;
  KinematicsData kin(head);
  const PoseFrames f = ComputeFrames(data, params, &kin);
  const Eigen::Isometry3d predicted = f.base_from_device.inverse() * f.base_from_tool;
  const Vector6d e = PoseError(data.device_from_tool, predicted);
  const double wp = 1.0 / data.sigma_position, wa = 1.0 / data.sigma_angle;
  Eigen::Map<Vector6d>(residuals) << wp * e.head<3>(), wa * e.tail<3>();
  if (!jacobians) return;

  // dr/dξ for a twist ξ of base_from_tool, and dr/dζ for a twist ζ of base_from_device.
  Eigen::Matrix<double, 6, 6> g = Eigen::Matrix<double, 6, 6>::Zero();
  g.topLeftCorner<3, 3>() = wp * data.device_from_tool.linear().transpose() * predicted.linear();
  g.bottomRightCorner<3, 3>() = wa * SO3RightJacobianInverse(e.tail<3>());
  const Eigen::Matrix<double, 6, 6> h = -g * TwistAdjoint(predicted.inverse());

  const std::vector<int>& links = f.chains.links;
  const int n = static_cast<int>(links.size());
  double* jq = jacobians[n + 2];
  const int nq = head.num_joints();
  if (jq) std::fill(jq, jq + kPoseResiduals * nq, 0.0);
  for (int j = 0; j < n; ++j) {
    const int link = links[j];
    const int joint = head.links()[link].joint;
    const bool want_q = jq && joint >= 0;
    if (!jacobians[j] && !want_q) continue;
    // The M1..M4 columns of each chain the link is on (a link on both moves both ends).
    Eigen::Matrix<double, 6, 4> jl = Eigen::Matrix<double, 6, 4>::Zero();
    if (f.chains.on_sensor[j]) jl += LinkErrorJacobian<6>(h, kin, link, f.base_from_device);
    if (f.chains.on_target[j]) jl += LinkErrorJacobian<6>(g, kin, link, f.base_from_tool);
    if (jacobians[j]) {
      Eigen::Map<Eigen::Matrix<double, 6, 4, Eigen::RowMajor>> out(jacobians[j]);
      out = jl;
    }
    if (want_q) {
      const int col = head.joints()[joint].type == JointType::kRevolute ? kTheta : kD;
      for (int r = 0; r < kPoseResiduals; ++r) jq[r * nq + joint] += jl(r, col);
    }
  }
  using Block6 = Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>;
  if (jacobians[n]) {
    Block6 out(jacobians[n]);
    out = h * BlockTwist(data.parent_from_device, data.device_correction, params[n]);
  }
  if (jacobians[n + 1]) {
    Block6 out(jacobians[n + 1]);
    out = g * BlockTwist(data.parent_from_tool, data.tool_correction, params[n + 1]);
  }
}

namespace {

class AnalyticPoseCost : public ceres::CostFunction {
 public:
  explicit AnalyticPoseCost(PoseResidualData d) : data_(std::move(d)) {
    set_num_residuals(kPoseResiduals);
    const int n = PoseCostBlocks(*data_.head, data_.device_link, data_.tool_link) - 3;
    for (int j = 0; j < n; ++j) mutable_parameter_block_sizes()->push_back(kDhParameters);
    mutable_parameter_block_sizes()->push_back(kPoseBlockSize);
    mutable_parameter_block_sizes()->push_back(kPoseBlockSize);
    mutable_parameter_block_sizes()->push_back(data_.head->num_joints());
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    EvaluatePoseAnalytic(data_, params, residuals, jacobians);
    return true;
  }

 private:
  PoseResidualData data_;
};

// The same exact model without derivatives, for ceres' central differences.
struct PoseFunctor {
  bool operator()(double const* const* params, double* residuals) const {
    EvaluatePoseAnalytic(data, params, residuals, nullptr);
    return true;
  }
  PoseResidualData data;
};

void CheckPoseData(const PoseResidualData& d) {
  const auto fail = [](const std::string& why) { throw std::invalid_argument("MakePoseCost: " + why); };
  if (!d.head) fail("no head");
  const int links = d.head->num_links();
  if (d.device_link < -1 || d.device_link >= links) fail("device link " + std::to_string(d.device_link) + " out of range");
  if (d.tool_link < -1 || d.tool_link >= links) fail("tool link " + std::to_string(d.tool_link) + " out of range");
  if (d.joints.size() != d.head->num_joints())
    fail("joint vector of size " + std::to_string(d.joints.size()) + " for a head with " +
         std::to_string(d.head->num_joints()) + " joints");
  if (!d.joints.allFinite()) fail("joint readings not finite");
  if (!(std::isfinite(d.sigma_position) && d.sigma_position > 0)) fail("sigma_position must be finite and > 0");
  if (!(std::isfinite(d.sigma_angle) && d.sigma_angle > 0)) fail("sigma_angle must be finite and > 0");
  if (!d.device_from_tool.matrix().allFinite()) fail("measured pose not finite");
}

}  // namespace

std::unique_ptr<ceres::CostFunction> MakePoseCost(JacobianKind kind, PoseResidualData data) {
  CheckPoseData(data);
  const int n = PoseCostBlocks(*data.head, data.device_link, data.tool_link) - 3;
  const int nq = data.head->num_joints();
  switch (kind) {
    case JacobianKind::kAnalytic:
      return std::make_unique<AnalyticPoseCost>(std::move(data));
    case JacobianKind::kNumeric: {
      auto cost = std::make_unique<ceres::DynamicNumericDiffCostFunction<PoseFunctor, ceres::CENTRAL>>(
          new PoseFunctor{std::move(data)});
      for (int j = 0; j < n; ++j) cost->AddParameterBlock(kDhParameters);
      cost->AddParameterBlock(kPoseBlockSize);
      cost->AddParameterBlock(kPoseBlockSize);
      cost->AddParameterBlock(nq);
      cost->SetNumResiduals(kPoseResiduals);
      return cost;
    }
    case JacobianKind::kAutodiff:
      break;
  }
  throw std::invalid_argument(std::string("MakePoseCost: no ") + JacobianKindName(kind) +
                              " derivative for pose residuals (analytic, or numeric for cross-checks)");
}

}  // namespace avs

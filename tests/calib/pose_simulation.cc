#include "pose_simulation.h"

#include "model/io/head_file.h"
#include "model/kinematics.h"
#include "model/units.h"

namespace avs::testing {

namespace {
Eigen::Isometry3d Exp(const Eigen::Vector3d& t, const Eigen::Vector3d& w) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = t;
  return d;
}
}  // namespace

Head TwoAxisPositioner() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/positioner-poses/head.yaml");
  return file.head;
}

PoseSimulation SimulatePoses(const Head& head, int tool_link, const Eigen::Isometry3d& base_from_device,
                             const Eigen::Isometry3d& link_from_tool, const PoseSimulationOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  PoseSimulation s;
  s.link_errors.resize(head.num_errors());
  for (int k = 0; k < head.num_errors(); ++k)
    s.link_errors[k] = n(rng) * (DhIsAngular(k % 4) ? o.link_angle_error : o.link_length_error);
  s.base_from_device = base_from_device;
  s.link_from_tool = link_from_tool * Exp(Eigen::Vector3d(u(rng), u(rng), u(rng)),
                                          DegToRad(0.5) * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  std::vector<std::string> ids;
  std::vector<Eigen::VectorXd> readings;
  for (int f = 0; f < o.frames; ++f) {
    Eigen::VectorXd q(head.num_joints()), reading(head.num_joints());
    for (int j = 0; j < head.num_joints(); ++j) {
      const Joint& jt = head.joints()[j];
      q[j] = 0.5 * (jt.lower + jt.upper) + 0.5 * (jt.upper - jt.lower) * u(rng);
      const bool rev = jt.type == JointType::kRevolute;
      reading[j] = q[j] + n(rng) * (rev ? o.encoder_noise_angle : o.encoder_noise_length);
    }
    ids.push_back("f" + std::to_string(100 + f).substr(1));
    s.true_joints.push_back(q);
    readings.push_back(reading);
  }
  s.set = MeasurePoses(head, s.link_errors, ids, s.true_joints, readings, tool_link, base_from_device, s.link_from_tool,
                       link_from_tool, o, &rng);
  return s;
}

PoseMeasurementSet MeasurePoses(const Head& head, const Eigen::VectorXd& link_errors,
                                const std::vector<std::string>& ids, const std::vector<Eigen::VectorXd>& true_joints,
                                const std::vector<Eigen::VectorXd>& readings, int tool_link,
                                const Eigen::Isometry3d& base_from_device, const Eigen::Isometry3d& true_link_from_tool,
                                const Eigen::Isometry3d& nominal_link_from_tool, const PoseSimulationOptions& o,
                                std::mt19937_64* rng) {
  std::normal_distribution<double> n(0, 1);
  PoseMeasurementSet set;
  set.path = "simulated";
  set.devices = {{"tracker", -1, std::nullopt, false, 1}};
  set.tools = {{"nest", tool_link, nominal_link_from_tool, false, 2}};
  KinematicsData kin(head);
  for (size_t f = 0; f < ids.size(); ++f) {
    ForwardKinematics(head, true_joints[f], &link_errors, &kin);
    const Eigen::Isometry3d exact = base_from_device.inverse() * kin.base_from_link[tool_link] * true_link_from_tool;
    PoseMeasurement m;
    m.id = ids[f];
    m.file = set.path;
    m.line = static_cast<int>(f) + 1;
    m.joints = readings[f];
    // The shipped datasets/positioner-poses depends on the order of the draws: a change needs the
    // files rewritten (PoseSolve.DISABLED_WriteShippedExample; ShippedExampleIsWhatTheSimulationWrites).
    const Eigen::Vector3d eta(n(*rng), n(*rng), n(*rng));
    const Eigen::Vector3d nu(n(*rng), n(*rng), n(*rng));
    m.device_from_tool = DisturbPose(exact, o.sigma_position, o.sigma_angle, eta, nu);
    m.sigma_position = o.sigma_position;
    m.sigma_angle = o.sigma_angle;
    set.measurements.push_back(m);
  }
  return set;
}

}  // namespace avs::testing

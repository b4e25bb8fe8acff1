// avs kinematics: each camera's pose at given joint values and its labelled error Jacobian
// (the M1..M4 columns, folded through the camera mount), as JSON, for a person checking a head
// file.
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/support_joints.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/parse_number.h"
#include "model/kinematics.h"
#include "model/units.h"


namespace avs::app {
namespace {

nlohmann::json Matrix(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::json r = nlohmann::json::array();
    for (int j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(r);
  }
  return rows;
}

int Run() {
  if (FLAGS_head.empty()) throw std::runtime_error("--head is required");
  const io::HeadFile hf = io::LoadHeadFile(FLAGS_head);
  // The head-file rule (io::HeadFile::ModelForUse): an as-built file means the as-built head.
  const Head head = hf.ModelForUse();
  if (hf.as_built) std::cerr << "avs kinematics: " << hf.ModelDescription() << "\n";
  const Eigen::VectorXd q = ParseJointsFlag(hf);
  KinematicsData data(head);
  ForwardKinematics(head, q, nullptr, &data);
  nlohmann::json joints = nlohmann::json::object();
  for (int j = 0; j < head.num_joints(); ++j) {
    const bool ang = head.joints()[j].type == JointType::kRevolute;
    joints[head.joints()[j].name] = q[j] / (ang ? hf.units.angle.radians : hf.units.length.millimetres);
  }
  nlohmann::json cams = nlohmann::json::array();
  for (int c = 0; c < head.num_cameras(); ++c) {
    const Eigen::Isometry3d pose = BaseFromCamera(head, data, c);
    Matrix6Xd jac(6, head.num_errors());
    CameraErrorJacobian(head, data, c, jac);
    nlohmann::json columns = nlohmann::json::array();
    for (int link : head.chain(c)) {
      for (int p = 0; p < 4; ++p) {
        const int k = 4 * link + p;
        columns.push_back({{"label", head.ErrorLabel(k)},
                           {"link", head.links()[link].name},
                           {"parameter", DhErrorName(p)},
                           {"per_unit", DhIsAngular(p) ? "rad" : "mm"},
                           {"translation_mm", {jac(0, k), jac(1, k), jac(2, k)}},
                           {"rotation_rad", {jac(3, k), jac(4, k), jac(5, k)}}});
      }
    }
    nlohmann::json chain = nlohmann::json::array();
    for (int link : head.chain(c)) chain.push_back(head.links()[link].name);
    cams.push_back({{"name", head.cameras()[c].name},
                    {"chain", chain},
                    {"base_from_camera", {{"rotation", Matrix(pose.linear())},
                                          {"translation_mm", {pose.translation().x(), pose.translation().y(), pose.translation().z()}},
                                          {"translation_" + hf.units.length.name,
                                           {pose.translation().x() / hf.units.length.millimetres,
                                            pose.translation().y() / hf.units.length.millimetres,
                                            pose.translation().z() / hf.units.length.millimetres}}}},
                    {"error_jacobian", {{"frame", "camera (twist of base_from_camera, right-multiplied)"},
                                        {"rows", {"dx_mm", "dy_mm", "dz_mm", "rx_rad", "ry_rad", "rz_rad"}},
                                        {"columns", columns}}}});
  }
  const nlohmann::json out = {{"head", head.name()}, {"model", hf.as_built ? "as-built" : "nominal"}, {"joints_" + hf.units.angle.name + "_or_" + hf.units.length.name, joints},
                              {"cameras", cams}};
  if (FLAGS_json.empty()) {
    std::cout << out.dump(2) << "\n";
  } else {
    io::WriteFileAtomically(FLAGS_json, out.dump(2) + "\n", {FLAGS_head});
    std::cerr << "avs kinematics: " << head.num_cameras() << " camera(s) of " << head.name() << " written to "
              << FLAGS_json << "\n";
  }
  return kExitOk;
}

}  // namespace

AVS_COMMAND("kinematics", "camera poses and labelled error Jacobians at given joints, as JSON",
            "avs kinematics --head datasets/heads/triclops.yaml --joints tilt=-10,verge_left=-20,verge_right=20",
            {"head", "joints", "json"}, Run);

}  // namespace avs::app

#include "model/depth_error.h"

namespace avs {

const char* ErrorModelName(ErrorModel m) {
  switch (m) {
    case ErrorModel::kFirstOrder:
      return "first-order";
    case ErrorModel::kEq20:
      return "eq20";
    case ErrorModel::kExact:
      return "exact";
  }
  return "?";
}

DepthErrorWorkspace::DepthErrorWorkspace(const Head& head)
    : nominal(head),
      perturbed(head),
      views(head.num_cameras()),
      triangulation_jacobians(head.num_cameras()),
      camera_jacobian(6, head.num_errors()),
      gradient(3, head.num_errors()) {}

void NominalViews(const Head& head, const KinematicsData& data, const Eigen::Vector2d& uv,
                  std::vector<CameraView>* views) {
  views->resize(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    CameraView& v = (*views)[c];
    v.camera_from_base = CameraFromBase(BaseFromCamera(head, data, c));
    v.focal_length = head.cameras()[c].focal_length;
    v.image_point = uv;
  }
}

Triangulation NominalPointAndGradient(const Head& head, const Eigen::VectorXd& q,
                                      const Eigen::Vector2d& uv, DepthErrorWorkspace* ws,
                                      bool with_gradient) {
  ForwardKinematics(head, q, nullptr, &ws->nominal);
  NominalViews(head, ws->nominal, uv, &ws->views);
  const int nc = head.num_cameras();
  Triangulation tri = Triangulate(ws->views.data(), nc);
  if (tri.status != TriangulationStatus::kOk || !with_gradient) return tri;
  TriangulationJacobian(ws->views.data(), nc, tri, ws->triangulation_jacobians.data());
  ws->gradient.setZero();
  for (int c = 0; c < nc; ++c) {
    // G += ∂P/∂ξ_c · J_c, block by block over the camera's chain (the other columns are zero).
    const Eigen::Isometry3d base_from_camera = BaseFromCamera(head, ws->nominal, c);
    for (int link : head.chain(c))
      ws->gradient.middleCols<4>(4 * link) +=
          LinkErrorJacobian<3>(ws->triangulation_jacobians[c], ws->nominal, link, base_from_camera);
  }
  return tri;
}

Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::Vector2d& uv,
                              const Eigen::VectorXd& errors, ErrorModel model,
                              DepthErrorWorkspace* ws) {
  const int nc = head.num_cameras();
  if (model == ErrorModel::kExact) {
    ForwardKinematics(head, q, &errors, &ws->perturbed);
    NominalViews(head, ws->perturbed, uv, &ws->views);
  } else {
    // Eq. 19-20 on each camera's end link, then eq. 34-35.
    ws->views.resize(nc);
    for (int c = 0; c < nc; ++c) {
      const Camera& cam = head.cameras()[c];
      const Eigen::Isometry3d& base_from_end = ws->nominal.base_from_link[cam.link];
      ChainErrorJacobian(head, ws->nominal, head.chain(c), base_from_end, ws->camera_jacobian);
      const Vector6d end_error = ws->camera_jacobian * errors;
      const Eigen::Matrix4d real = FirstOrderPose(base_from_end, end_error);
      CameraView& v = ws->views[c];
      v.camera_from_base = CameraFromBase(Eigen::Matrix4d(real * cam.link_from_camera.matrix()));
      v.focal_length = cam.focal_length;
      v.image_point = uv;
    }
  }
  return Triangulate(ws->views.data(), nc);
}

}  // namespace avs

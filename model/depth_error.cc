#include "model/depth_error.h"

#include <cmath>
#include <stdexcept>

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

const char* PointStatusName(PointStatus s) {
  switch (s) {
    case PointStatus::kOk: return "ok";
    case PointStatus::kDegenerate: return "degenerate";
    case PointStatus::kBehindCamera: return "behind";
    case PointStatus::kNotVisible: return "not-visible";
    case PointStatus::kOutsideDepthRange: return "outside-depth-range";
  }
  return "?";
}

PointStatus ToPointStatus(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::kOk: return PointStatus::kOk;
    case TriangulationStatus::kDegenerate: return PointStatus::kDegenerate;
    case TriangulationStatus::kBehindCamera: return PointStatus::kBehindCamera;
  }
  return PointStatus::kDegenerate;
}

DepthErrorWorkspace::DepthErrorWorkspace(const Head& head)
    : nominal(head),
      perturbed(head),
      views(head.num_cameras()),
      triangulation_jacobians(head.num_cameras()),
      camera_jacobian(6, head.num_errors()),
      gradient(3, head.num_errors()),
      image_points(head.num_cameras(), Eigen::Vector2d::Zero()) {}

void CameraViews(const Head& head, const KinematicsData& data, const Eigen::Vector2d* image_points,
                 std::vector<CameraView>* views) {
  views->resize(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    CameraView& v = (*views)[c];
    v.camera_from_base = CameraFromBase(BaseFromCamera(head, data, c));
    v.focal_length = head.cameras()[c].focal_length;
    v.image_point = image_points[c];
  }
}

namespace {

// G = Σ_c ∂P/∂ξ_c · J_c at the triangulation tri of ws->views (needs ws->nominal).
void Gradient(const Head& head, const Triangulation& tri, DepthErrorWorkspace* ws) {
  const int nc = head.num_cameras();
  TriangulationJacobian(ws->views.data(), nc, tri, ws->triangulation_jacobians.data());
  ws->gradient.setZero();
  for (int c = 0; c < nc; ++c) {
    // G += ∂P/∂ξ_c · J_c, block by block over the camera's chain (the other columns are zero).
    const Eigen::Isometry3d base_from_camera = BaseFromCamera(head, ws->nominal, c);
    for (int link : head.chain(c))
      ws->gradient.middleCols<4>(4 * link) +=
          LinkErrorJacobian<3>(ws->triangulation_jacobians[c], ws->nominal, link, base_from_camera);
  }
}

// Projects the base-frame point x into every camera of ws->views (pinhole, eq. 21), checking that
// it is in front and inside the half-angles (0: unchecked).
PointStatus Project(const Head& head, const Eigen::Vector3d& x, double half_x, double half_y,
                    DepthErrorWorkspace* ws) {
  for (int c = 0; c < head.num_cameras(); ++c) {
    CameraView& v = ws->views[c];
    const Eigen::Vector3d p = v.camera_from_base.leftCols<3>() * x + v.camera_from_base.col(3);
    if (!(p.z() > 0)) return PointStatus::kBehindCamera;
    if ((half_x > 0 && std::abs(std::atan2(p.x(), p.z())) > half_x) ||
        (half_y > 0 && std::abs(std::atan2(p.y(), p.z())) > half_y))
      return PointStatus::kNotVisible;
    v.image_point = v.focal_length * p.head<2>() / p.z();
    ws->image_points[c] = v.image_point;
  }
  return PointStatus::kOk;
}

}  // namespace

Triangulation NominalPointAndGradient(const Head& head, const Eigen::VectorXd& q,
                                      const Eigen::Vector2d& uv, DepthErrorWorkspace* ws,
                                      bool with_gradient) {
  ForwardKinematics(head, q, nullptr, &ws->nominal);
  ws->image_points.assign(head.num_cameras(), uv);
  CameraViews(head, ws->nominal, ws->image_points.data(), &ws->views);
  const Triangulation tri = Triangulate(ws->views.data(), head.num_cameras());
  if (tri.status == TriangulationStatus::kOk && with_gradient) Gradient(head, tri, ws);
  return tri;
}

PointStatus NominalStudyPoint(const Head& head, const SweepDomain& domain, size_t point,
                              const Eigen::VectorXd& q, DepthErrorWorkspace* ws, bool with_gradient,
                              Triangulation* tri) {
  *tri = Triangulation{};
  if (domain.point_kind == StudyPointKind::kImage) {
    *tri = NominalPointAndGradient(head, q, domain.image_points[point], ws, false);
  } else {
    ForwardKinematics(head, q, nullptr, &ws->nominal);
    CameraViews(head, ws->nominal, ws->image_points.data(), &ws->views);
    Eigen::Vector3d x;
    if (domain.point_kind == StudyPointKind::kWorkspace) {
      x = domain.workspace_points[point];
    } else {
      // The cyclopean ray: mean camera centre, mean optical axis (the cameras' z in the base frame).
      Eigen::Vector3d centre = Eigen::Vector3d::Zero(), axis = Eigen::Vector3d::Zero();
      for (int c = 0; c < head.num_cameras(); ++c) {
        const Eigen::Isometry3d base_from_camera = BaseFromCamera(head, ws->nominal, c);
        centre += base_from_camera.translation();
        axis += base_from_camera.linear().col(2);
      }
      centre /= head.num_cameras();
      if (!(axis.norm() > 1e-9 * head.num_cameras())) return PointStatus::kDegenerate;
      x = centre + domain.gaze_distances[point] * axis.normalized();
    }
    const PointStatus seen = Project(head, x, domain.half_angle_x, domain.half_angle_y, ws);
    if (seen != PointStatus::kOk) return seen;
    *tri = Triangulate(ws->views.data(), head.num_cameras());
  }
  if (tri->status != TriangulationStatus::kOk) return ToPointStatus(tri->status);
  const double range = tri->point.norm();
  if (range < domain.min_range || (domain.max_range > 0 && range > domain.max_range)) {
    tri->status = TriangulationStatus::kDegenerate;  // not usable: the record's status says why
    return PointStatus::kOutsideDepthRange;
  }
  if (with_gradient) Gradient(head, *tri, ws);
  return PointStatus::kOk;
}

Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::Vector2d& uv,
                              const Eigen::VectorXd& errors, ErrorModel model,
                              DepthErrorWorkspace* ws) {
  ws->image_points.assign(head.num_cameras(), uv);
  return PointWithErrors(head, q, errors, model, ws);
}

Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd& errors,
                              ErrorModel model, DepthErrorWorkspace* ws) {
  const int nc = head.num_cameras();
  if (model == ErrorModel::kFirstOrder)
    throw std::invalid_argument(
        "PointWithErrors: the first-order model is P^N + G·e (NominalPointAndGradient's gradient), not a "
        "re-triangulation; ask for kEq20 or kExact");
  if (model == ErrorModel::kExact) {
    ForwardKinematics(head, q, &errors, &ws->perturbed);
    CameraViews(head, ws->perturbed, ws->image_points.data(), &ws->views);
  } else {
    // Eq. 19-20 on each camera's end link, then eq. 34-35.
    ws->views.resize(nc);
    for (int c = 0; c < nc; ++c) {
      const Camera& cam = head.cameras()[c];
      const Eigen::Isometry3d base_from_end = BaseFromLink(ws->nominal, cam.link);
      ChainErrorJacobian(head, ws->nominal, head.chain(c), base_from_end, ws->camera_jacobian);
      const Vector6d end_error = ws->camera_jacobian * errors;
      const Eigen::Matrix4d real = FirstOrderPose(base_from_end, end_error);
      CameraView& v = ws->views[c];
      v.camera_from_base = CameraFromBase(Eigen::Matrix4d(real * cam.link_from_camera.matrix()));
      v.focal_length = cam.focal_length;
      v.image_point = ws->image_points[c];
    }
  }
  return Triangulate(ws->views.data(), nc);
}

}  // namespace avs

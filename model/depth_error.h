#pragma once
// The depth-estimation error of a stereo head at one joint configuration (paper Section 4,
// eq. 39): E = P − P^N, where P^N is the point triangulated (eq. 36) from the nominal camera poses
// and P the point triangulated from the same image point with the poses of the erroneous head.
//
// Three models of P:
//   kFirstOrder  E = G·e, G = ∂P/∂e = Σ_c ∂P/∂ξ_c · J_c: the triangulation's derivative chained
//                with each camera's Wu error Jacobian J_c (M1..M4). Linear in the errors e.
//   kEq20        the paper's own procedure: T^R = T + dT (eq. 19-20) for each end link, the camera
//                operator A_c appended (eq. 34-35), inverted and re-triangulated.
//   kExact       DH with p + e for every link (exact perturbed kinematics), re-triangulated.
// All three agree to first order; they differ by O(|e|²).
#include <Eigen/Core>
#include <vector>

#include "model/head.h"
#include "model/kinematics.h"
#include "model/sweep_domain.h"
#include "model/triangulation.h"

namespace avs {

enum class ErrorModel { kFirstOrder, kEq20, kExact };
const char* ErrorModelName(ErrorModel m);  // "first-order", "eq20", "exact"

// Why a study point is (not) evaluated at a configuration.
enum class PointStatus {
  kOk,
  kDegenerate,          // the rays are parallel (parallel rig in image mode, one camera, coincident
                        // cameras) or the gaze is undefined (optical axes cancel)
  kBehindCamera,        // the point is behind (or on the centre plane of) a camera
  kNotVisible,          // outside a camera's stated field of view
  kOutsideDepthRange,   // |P^N| outside the study's depth range
};
const char* PointStatusName(PointStatus s);  // "ok", "degenerate", "behind", "not-visible", "outside-depth-range"
PointStatus ToPointStatus(TriangulationStatus s);

// Per-thread buffers, sized from the head.
struct DepthErrorWorkspace {
  explicit DepthErrorWorkspace(const Head& head);
  KinematicsData nominal;
  KinematicsData perturbed;
  std::vector<CameraView> views;
  std::vector<Matrix36d> triangulation_jacobians;
  Matrix6Xd camera_jacobian;
  Eigen::Matrix3Xd gradient;  // G, 3 × num_errors
  std::vector<Eigen::Vector2d> image_points;  // per camera: the study point's (u, v), mm
};

// Nominal point P^N and gradient G at joints q, the image point uv (mm) the same in every camera.
// On return ws->nominal holds the nominal link frames and ws->gradient holds G when the status
// is kOk (G is only computed for kOk).
Triangulation NominalPointAndGradient(const Head& head, const Eigen::VectorXd& q,
                                      const Eigen::Vector2d& uv, DepthErrorWorkspace* ws,
                                      bool with_gradient = true);

// Study point `point` of the domain (any StudyPointKind) at joints q: P^N, and G when
// with_gradient and the status is kOk. Task-space points are projected into each camera with the
// nominal poses and checked for visibility (sweep_domain.h); the depth range is applied to P^N.
// On return ws->image_points holds every camera's image point (for PointWithErrors), ws->nominal
// the nominal link frames. `tri` receives the triangulation (its status is kOk only if the
// returned status is).
PointStatus NominalStudyPoint(const Head& head, const SweepDomain& domain, size_t point,
                              const Eigen::VectorXd& q, DepthErrorWorkspace* ws, bool with_gradient,
                              Triangulation* tri);

// The point P of the erroneous head under kEq20 or kExact, triangulated from the image points
// in ws->image_points (set by NominalStudyPoint or the uv overload). kFirstOrder is P^N + G·e
// (no re-triangulation): asking for it here throws std::invalid_argument.
// Requires ws->nominal from NominalPointAndGradient / NominalStudyPoint at the same q (kEq20
// builds on it).
Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd& errors,
                              ErrorModel model, DepthErrorWorkspace* ws);
// The same with the image point uv in every camera.
Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::Vector2d& uv,
                              const Eigen::VectorXd& errors, ErrorModel model,
                              DepthErrorWorkspace* ws);

// Camera views at the link frames `data` (the rigid poses), camera c seeing image_points[c].
void CameraViews(const Head& head, const KinematicsData& data, const Eigen::Vector2d* image_points,
                 std::vector<CameraView>* views);

}  // namespace avs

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
#include "model/triangulation.h"

namespace avs {

enum class ErrorModel { kFirstOrder, kEq20, kExact };
const char* ErrorModelName(ErrorModel m);  // "first-order", "eq20", "exact"

// Per-thread buffers, sized from the head.
struct DepthErrorWorkspace {
  explicit DepthErrorWorkspace(const Head& head);
  KinematicsData nominal;
  KinematicsData perturbed;
  std::vector<CameraView> views;
  std::vector<Matrix36d> triangulation_jacobians;
  Matrix6Xd camera_jacobian;
  Eigen::Matrix3Xd gradient;  // G, 3 × num_errors
};

// Nominal point P^N and gradient G at joints q, the image point uv (mm) the same in every camera.
// On return ws->nominal holds the nominal link frames and ws->gradient holds G when the status
// is kOk (G is only computed for kOk).
Triangulation NominalPointAndGradient(const Head& head, const Eigen::VectorXd& q,
                                      const Eigen::Vector2d& uv, DepthErrorWorkspace* ws,
                                      bool with_gradient = true);

// The point P of the erroneous head under kEq20 or kExact (for kFirstOrder use P^N + G·e).
// Requires ws->nominal from NominalPointAndGradient at the same q (kEq20 builds on it).
Triangulation PointWithErrors(const Head& head, const Eigen::VectorXd& q, const Eigen::Vector2d& uv,
                              const Eigen::VectorXd& errors, ErrorModel model,
                              DepthErrorWorkspace* ws);

// Nominal camera views at q (the rigid poses), e.g. for callers that triangulate other points.
void NominalViews(const Head& head, const KinematicsData& data, const Eigen::Vector2d& uv,
                  std::vector<CameraView>* views);

}  // namespace avs

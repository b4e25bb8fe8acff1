// The paper's design sweep (Section 4, paper mode) written with Orocos KDL: the fair C++ baseline
// of issue 15. What a competent KDL user writes: KDL::Frame::DH frames composed along each camera's
// chain, the least-squares point of eq. 36, the gradient dP/de by central finite differences once
// per configuration and reused by every plan, E = G·t with every tolerance at + (Section 6's
// mode). Prints per plan the maximum relative error |E|/|P^N|, as `avs design --mode paper
// --model first-order` does (the numbers must agree before the two are timed).
//
//   build/tests/benchmarks/kdl_sweep datasets/heads/triclops.yaml datasets/plans/triclops-table1.yaml
//
// The head, plans and study grid are read with avs's loaders (not timed apart: a whole-process
// comparison includes them on both sides); the sweep itself uses KDL and Eigen only.
#include <kdl/frames.hpp>

#include <Eigen/Dense>
#include <cstdio>
#include <vector>

#include "model/io/head_file.h"
#include "model/io/plan_file.h"

namespace {

struct Point {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool ok = false;
};

class KdlHead {
 public:
  explicit KdlHead(const avs::Head& head) : head_(head), frames_(head.num_links()) {
    for (const avs::Camera& c : head.cameras()) {
      const Eigen::Matrix4d m = c.link_from_camera.matrix();
      mounts_.emplace_back(KDL::Rotation(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2)),
                           KDL::Vector(m(0, 3), m(1, 3), m(2, 3)));
    }
  }

  // The least-squares point of the image point uv (the same in every camera), link errors e.
  Point Triangulate(const Eigen::VectorXd& q, const Eigen::VectorXd& e, const Eigen::Vector2d& uv) {
    for (int i = 0; i < head_.num_links(); ++i) {
      const avs::DhParameters p = head_.LinkParameters(i, q, &e);
      const KDL::Frame a = KDL::Frame::DH(p.r, p.alpha, p.d, p.theta);
      const int parent = head_.links()[i].parent;
      frames_[i] = parent < 0 ? a : frames_[parent] * a;
    }
    Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    views_.clear();
    for (int c = 0; c < head_.num_cameras(); ++c) {
      const KDL::Frame inv = (frames_[head_.cameras()[c].link] * mounts_[c]).Inverse();
      Eigen::Matrix<double, 3, 4> cb;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) cb(r, k) = inv.M(r, k);
        cb(r, 3) = inv.p(r);
      }
      const double f = head_.cameras()[c].focal_length;
      Eigen::Matrix<double, 2, 3> l;
      l << f, 0, -uv.x(), 0, f, -uv.y();
      const Eigen::Matrix<double, 2, 3> a = l * cb.leftCols<3>();
      const Eigen::Vector2d b = -l * cb.col(3);
      n += a.transpose() * a;
      atb += a.transpose() * b;
      views_.push_back(cb);
    }
    Point out;
    Eigen::Matrix3d inv;
    bool invertible = false;
    double det = 0;
    n.computeInverseAndDetWithCheck(inv, det, invertible);
    if (!invertible || !(n.norm() * inv.norm() < 1e12)) return out;
    out.p = inv * atb;
    out.ok = true;
    for (const auto& cb : views_) out.ok = out.ok && cb.row(2).head<3>().dot(out.p) + cb(2, 3) > 0;
    return out;
  }

 private:
  const avs::Head& head_;
  std::vector<KDL::Frame> frames_, mounts_;
  std::vector<Eigen::Matrix<double, 3, 4>> views_;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: kdl_sweep HEAD.yaml PLANS.yaml\n");
    return 2;
  }
  const avs::io::HeadFile hf = avs::io::LoadHeadFile(argv[1]);
  const avs::io::PlanFile plans = avs::io::LoadPlanFile(argv[2], hf.head);
  const avs::SweepDomain& d = *hf.study;
  const avs::Head& head = hf.head;
  const int ne = head.num_errors();
  std::vector<Eigen::VectorXd> tolerances;
  for (const avs::TolerancePlan& p : plans.plans) tolerances.push_back(p.ToleranceVector(head));
  std::vector<double> peak(tolerances.size(), 0);
  KdlHead kdl(head);
  const auto grid = d.Grid();
  const Eigen::Vector2d uv = d.image_points[0];
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(ne);
  Eigen::VectorXd axis, q, ep, em;
  Eigen::Matrix3Xd g(3, ne);
  size_t evaluated = 0;
  const double h = 1e-6;
  for (size_t i = 0; i < d.NumConfigurations(); ++i) {
    d.Configuration(i, grid, &axis, &q);
    const Point p0 = kdl.Triangulate(q, zero, uv);
    if (!p0.ok) continue;
    ++evaluated;
    for (int k = 0; k < ne; ++k) {  // the gradient once per configuration
      ep = em = zero;
      ep[k] = h;
      em[k] = -h;
      g.col(k) = (kdl.Triangulate(q, ep, uv).p - kdl.Triangulate(q, em, uv).p) / (2 * h);
    }
    const double range = p0.p.norm();
    for (size_t p = 0; p < tolerances.size(); ++p)  // reused by every plan
      peak[p] = std::max(peak[p], (g * tolerances[p]).norm() / range);
  }
  std::printf("kdl sweep: %zu configurations, %zu evaluated\n", d.NumConfigurations(), evaluated);
  for (size_t p = 0; p < tolerances.size(); ++p)
    std::printf("plan %s: paper max relative error %.4f %%\n", plans.plans[p].name.c_str(), 100 * peak[p]);
  return 0;
}

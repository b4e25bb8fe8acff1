#include "random_head.h"

#include "model/units.h"

namespace avs::testing {

namespace {
double Uniform(std::mt19937_64* rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(*rng);
}
double RandomAlpha(std::mt19937_64* rng) {
  switch (std::uniform_int_distribution<int>(0, 3)(*rng)) {
    case 0:
      return 0;
    case 1:
      return kPi / 2;
    case 2:
      return -kPi / 2;
    default:
      return Uniform(rng, -kPi, kPi);
  }
}
Eigen::Isometry3d RandomMount(std::mt19937_64* rng) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d axis =
      Eigen::Vector3d(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1)).normalized();
  t.linear() = Eigen::AngleAxisd(Uniform(rng, -kPi, kPi), axis).toRotationMatrix();
  t.translation() = Eigen::Vector3d(Uniform(rng, -30, 30), Uniform(rng, -30, 30), Uniform(rng, -30, 30));
  return t;
}
}  // namespace

Head RandomHead(std::mt19937_64* rng, const RandomHeadOptions& o) {
  std::vector<Joint> joints;
  std::vector<Link> links;
  auto add_link = [&](const std::string& name, int parent) {
    Joint j;
    j.name = "q_" + name;
    const bool prismatic = o.allow_prismatic && Uniform(rng, 0, 1) < 0.3;
    j.type = prismatic ? JointType::kPrismatic : JointType::kRevolute;
    j.lower = prismatic ? -50 : -kPi / 2;
    j.upper = prismatic ? 50 : kPi / 2;
    joints.push_back(j);
    Link l;
    l.name = name;
    l.parent = parent;
    l.joint = static_cast<int>(joints.size()) - 1;
    l.nominal = {Uniform(rng, -kPi, kPi), Uniform(rng, -100, 100), Uniform(rng, -100, 100), RandomAlpha(rng)};
    links.push_back(l);
    return static_cast<int>(links.size()) - 1;
  };
  int parent = -1;
  for (int i = 0; i < o.shared_links; ++i) parent = add_link("s" + std::to_string(i), parent);
  std::vector<Camera> cameras;
  for (int c = 0; c < o.cameras; ++c) {
    int p = parent;
    for (int i = 0; i < o.branch_links; ++i)
      p = add_link("b" + std::to_string(c) + "_" + std::to_string(i), p);
    Camera cam;
    cam.name = "cam" + std::to_string(c);
    cam.link = p;
    cam.link_from_camera = RandomMount(rng);
    cam.focal_length = Uniform(rng, 4, 30);
    cameras.push_back(cam);
  }
  return Head("random", joints, links, cameras);
}

Eigen::VectorXd RandomJoints(const Head& head, std::mt19937_64* rng) {
  Eigen::VectorXd q(head.num_joints());
  for (int i = 0; i < head.num_joints(); ++i)
    q[i] = Uniform(rng, head.joints()[i].lower, head.joints()[i].upper);
  return q;
}

Eigen::VectorXd RandomErrors(const Head& head, std::mt19937_64* rng, double angle, double length) {
  Eigen::VectorXd e(head.num_errors());
  for (int k = 0; k < e.size(); ++k) {
    const double s = DhIsAngular(k % 4) ? angle : length;
    e[k] = Uniform(rng, -s, s);
  }
  return e;
}

Head RandomStereoHead(std::mt19937_64* rng) {
  auto u = [&](double s) { return Uniform(rng, -s, s); };
  std::vector<Joint> joints = {
      {"pan", JointType::kRevolute, -1.5, 1.5},
      {"tilt", JointType::kRevolute, -1.0, 0.5},
      {"vl", JointType::kRevolute, -0.7, 0.1},
      {"vr", JointType::kRevolute, -0.1, 0.7},
  };
  const double b = 60 + u(20);
  std::vector<Link> links = {
      {"1", -1, 0, {u(0.1), u(5), u(5), kPi / 2 + u(0.05)}},
      {"2L", 0, 1, {u(0.1), -b + u(3), u(5), -kPi / 2 + u(0.05)}},
      {"2R", 0, 1, {u(0.1), b + u(3), u(5), -kPi / 2 + u(0.05)}},
      {"3L", 1, 2, {u(0.1), u(5), u(5), u(0.05)}},
      {"3R", 2, 3, {u(0.1), u(5), u(5), u(0.05)}},
  };
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // z_c along x_3, x_c right, y_c down
  std::vector<Camera> cams = {{"left", 3, mount, 8 + u(2)}, {"right", 4, mount, 8 + u(2)}};
  return Head("random-stereo", joints, links, cams);
}

}  // namespace avs::testing

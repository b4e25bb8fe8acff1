#include "random_head.h"

#include "model/kinematics.h"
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

const char* HeadFamilyName(HeadFamily family) {
  switch (family) {
    case HeadFamily::kSkewVergence:
      return "skew-vergence";
    case HeadFamily::kSlide:
      return "slide";
    case HeadFamily::kParallelRig:
      return "parallel-rig";
  }
  return "?";
}

namespace {
// The mount that puts camera `camera`'s centre at `centre` (base frame, at the middle joints) and
// points its optical axis along `forward`, x right (horizontal), y down, rolled by `roll`.
Eigen::Isometry3d AimedMount(const Head& head, int camera, const Eigen::Vector3d& centre,
                             const Eigen::Vector3d& forward, double roll) {
  KinematicsData kin(head);
  ForwardKinematics(head, head.MidJoints(), nullptr, &kin);
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();
  base_from_camera.linear() << x, z.cross(x), z;
  base_from_camera.linear() = base_from_camera.linear() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
  base_from_camera.translation() = centre;
  return kin.base_from_link[head.cameras()[camera].link].inverse() * base_from_camera;
}
}  // namespace

Head RandomCameraHead(HeadFamily family, std::mt19937_64* rng, double target_distance) {
  auto u = [&](double s) { return Uniform(rng, -s, s); };
  auto between = [&](double lo, double hi) { return Uniform(rng, lo, hi) * (Uniform(rng, 0, 1) < 0.5 ? -1 : 1); };
  const double deg = kPi / 180;
  // A twist of 90° ± 8-20°: skewed, and a few mm of r: the axes do not intersect.
  auto skew90 = [&] { return kPi / 2 + between(8 * deg, 20 * deg); };
  std::vector<Joint> joints = {{"pan", JointType::kRevolute, -12 * deg, 12 * deg},
                               {"tilt", JointType::kRevolute, -9 * deg, 9 * deg}};
  std::vector<Link> links = {{"pan", -1, 0, {u(0.2), 30 + u(20), between(4, 15), skew90()}}};
  std::vector<int> camera_links;
  double baseline = 0;
  switch (family) {
    case HeadFamily::kSkewVergence: {
      joints.push_back({"verge_left", JointType::kRevolute, -5 * deg, 5 * deg});
      joints.push_back({"verge_right", JointType::kRevolute, -5 * deg, 5 * deg});
      // Fixed offset link: α far from 0 and ±90°.
      links.push_back({"offset", 0, -1, {u(0.5), 15 + u(10), between(8, 25), between(25 * deg, 65 * deg)}});
      const double b = 50 + u(15);
      links.push_back({"tilt_left", 1, 1, {u(0.2), -b + u(5), between(3, 10), skew90()}});
      links.push_back({"tilt_right", 1, 1, {u(0.2), b + u(5), between(3, 10), skew90()}});
      links.push_back({"verge_left", 2, 2, {u(0.3), u(8), between(3, 12), between(20 * deg, 70 * deg)}});
      links.push_back({"verge_right", 3, 3, {u(0.3), u(8), between(3, 12), between(20 * deg, 70 * deg)}});
      camera_links = {4, 5};
      break;
    }
    case HeadFamily::kSlide: {
      joints.push_back({"slide", JointType::kPrismatic, -30, 30});
      joints.push_back({"verge", JointType::kRevolute, -5 * deg, 5 * deg});
      links.push_back({"tilt", 0, 1, {u(0.3), u(10), between(5, 20), skew90()}});
      // The slide: d is its joint variable, the nominal d the carriage's mid position.
      links.push_back({"slide", 1, 2, {u(0.5), between(60, 100), between(3, 10), between(20 * deg, 70 * deg)}});
      links.push_back({"verge", 2, 3, {u(0.3), u(10), between(3, 10), skew90()}});
      camera_links = {1, 3};
      break;
    }
    case HeadFamily::kParallelRig: {
      links.push_back({"tilt", 0, 1, {u(0.3), u(10), between(5, 20), skew90()}});
      links.push_back({"bar", 1, -1, {u(0.5), 20 + u(10), between(10, 30), between(20 * deg, 70 * deg)}});
      camera_links = {2, 2};
      baseline = Uniform(rng, 80, 160);
      break;
    }
  }
  std::vector<Camera> cams;
  for (size_t c = 0; c < camera_links.size(); ++c)
    cams.push_back({c == 0 ? "left" : "right", camera_links[c], Eigen::Isometry3d::Identity(), 8 + u(2)});
  const Head unaimed("unaimed", joints, links, cams);
  KinematicsData kin(unaimed);
  ForwardKinematics(unaimed, unaimed.MidJoints(), nullptr, &kin);
  const Eigen::Vector3d look_at(target_distance, u(0.05 * target_distance), u(0.05 * target_distance));
  for (size_t c = 0; c < cams.size(); ++c) {
    const double side = c == 0 ? -1 : 1;
    // Centre: near the camera link's origin (a parallel rig: half the baseline to the side).
    Eigen::Vector3d centre = kin.base_from_link[cams[c].link].translation() +
                             Eigen::Vector3d(u(15), u(15) - side * baseline / 2, u(15));
    const Eigen::Vector3d forward =
        baseline > 0 ? Eigen::Vector3d(look_at - kin.base_from_link[cams[c].link].translation()) : Eigen::Vector3d(look_at - centre);
    cams[c].link_from_camera = AimedMount(unaimed, static_cast<int>(c), centre, forward, u(3 * deg));
  }
  return Head(std::string("random-") + HeadFamilyName(family), joints, links, cams);
}

}  // namespace avs::testing

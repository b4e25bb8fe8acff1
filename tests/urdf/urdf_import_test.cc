// `avs import urdf` (urdf/urdf_head.h): the imported head, read back through the head-file
// format, puts every camera where the URDF's own forward kinematics (tests/urdf/
// urdf_test_support.h, computed from the joints' origins and axes, not from DH) puts it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>

#include "model/io/head_file.h"
#include "model/io/input_error.h"
#include "model/kinematics.h"
#include "temp_dir.h"
#include "urdf/urdf_head.h"
#include "urdf_test_support.h"

namespace avs {
namespace {

using testing::SpecJoint;

struct Case {
  std::vector<SpecJoint> joints;
  std::string base;
  std::vector<std::string> frames;
};

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

urdfio::ImportOptions OptionsFor(const Case& c) {
  urdfio::ImportOptions o;
  o.base = c.base;
  o.camera_frames = c.frames;
  o.focal_length_mm = 8;
  return o;
}

// Random joint values within the limits: internal units (q) and URDF units (rad, m) by name.
void RandomJoints(const Head& head, std::mt19937& rng, Eigen::VectorXd* q, std::map<std::string, double>* qu) {
  q->resize(head.num_joints());
  qu->clear();
  for (int j = 0; j < head.num_joints(); ++j) {
    const Joint& jt = head.joints()[j];
    (*q)[j] = std::uniform_real_distribution<double>(jt.lower, jt.upper)(rng);
    (*qu)[jt.name] = jt.type == JointType::kPrismatic ? (*q)[j] / 1000.0 : (*q)[j];
  }
}

// Imports, writes the head file, loads it, and returns the largest camera-pose difference
// (translation mm, rotation: Frobenius of ΔR) over `samples` random joint vectors in the limits.
std::pair<double, double> ImportError(const Case& c, int samples, uint32_t seed, std::optional<io::HeadFile>* loaded = nullptr,
                                      std::vector<std::string>* notes = nullptr) {
  const std::string dir = testing::UniqueTempDir("urdf-import");
  const std::string urdf_path = WriteFile(dir, "robot.urdf", testing::UrdfText("robot", c.joints));
  const urdfio::ImportOptions o = OptionsFor(c);
  const urdfio::ImportedHead imp = urdfio::ImportUrdf(urdf_path, o);
  if (notes) *notes = imp.notes;
  const std::string head_path = WriteFile(dir, "head.yaml", urdfio::FormatImportedHead(imp, urdf_path, o));
  const io::HeadFile hf = io::LoadHeadFile(head_path);
  if (loaded) *loaded = hf;
  const Head& head = hf.head;
  std::mt19937 rng(seed);
  double dt = 0, dr = 0;
  KinematicsData data(head);
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd q;
    std::map<std::string, double> qu;  // URDF units
    RandomJoints(head, rng, &q, &qu);
    ForwardKinematics(head, q, nullptr, &data);
    for (size_t ci = 0; ci < c.frames.size(); ++ci) {
      Eigen::Isometry3d want = testing::SpecFk(c.joints, c.base, c.frames[ci], qu);
      if (c.frames[ci].find("_optical_frame") == std::string::npos) want = want * testing::BodyFromOpticalForTest();
      const Eigen::Isometry3d got = BaseFromCamera(head, data, static_cast<int>(ci));
      dt = std::max(dt, (got.translation() - want.translation()).norm());
      dr = std::max(dr, (got.linear() - want.linear()).norm());
    }
  }
  std::filesystem::remove_all(dir);
  return {dt, dr};
}

SpecJoint J(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
            Eigen::Vector3d xyz, Eigen::Vector3d rpy, Eigen::Vector3d axis, double lower = -1.2, double upper = 1.3) {
  SpecJoint j;
  j.name = name, j.type = type, j.parent = parent, j.child = child, j.xyz = xyz, j.rpy = rpy, j.axis = axis;
  j.lower = lower, j.upper = upper;
  return j;
}

const Eigen::Vector3d kX = Eigen::Vector3d::UnitX(), kY = Eigen::Vector3d::UnitY(), kZ = Eigen::Vector3d::UnitZ(),
                      k0 = Eigen::Vector3d::Zero();
const Eigen::Vector3d kOptical(-M_PI / 2, 0, -M_PI / 2);

Case PanTilt() {
  return {{J("pan", "revolute", "base_link", "pan_link", Eigen::Vector3d(0, 0, 0.1), k0, kZ),
           J("tilt", "revolute", "pan_link", "tilt_link", Eigen::Vector3d(0.02, 0, 0.05), k0, kY, -0.7, 0.9),
           J("left_mount", "fixed", "tilt_link", "left_camera_optical_frame", Eigen::Vector3d(0.03, 0.06, 0.01), kOptical, kZ),
           J("right_mount", "fixed", "tilt_link", "right_camera_optical_frame", Eigen::Vector3d(0.03, -0.06, 0.01), kOptical, kZ)},
          "base_link",
          {"left_camera_optical_frame", "right_camera_optical_frame"}};
}

// TRICLOPS-like: tilt carries two vergence joints; camera frames in the ROS body convention.
Case StereoVergence() {
  return {{J("pan", "revolute", "base_link", "pan_link", Eigen::Vector3d(0.01, -0.02, 0.12), Eigen::Vector3d(0, 0, 0.3), kZ),
           J("tilt", "revolute", "pan_link", "tilt_link", Eigen::Vector3d(0, 0, 0.04), k0, Eigen::Vector3d(0, -1, 0)),
           J("verge_left", "revolute", "tilt_link", "left_eye", Eigen::Vector3d(0.01, 0.14, 0.02), k0, kZ, -0.6, 0.6),
           J("verge_right", "revolute", "tilt_link", "right_eye", Eigen::Vector3d(0.01, -0.14, 0.02), k0, kZ, -0.6, 0.6),
           J("left_cam", "fixed", "left_eye", "left_camera", Eigen::Vector3d(0.05, 0, 0), Eigen::Vector3d(0.01, -0.02, 0.03), kZ),
           J("right_cam", "fixed", "right_eye", "right_camera", Eigen::Vector3d(0.05, 0, 0), Eigen::Vector3d(-0.01, 0.02, 0.01), kZ)},
          "base_link",
          {"left_camera", "right_camera"}};
}

Case Prismatic() {
  return {{J("slide", "prismatic", "world", "carriage", Eigen::Vector3d(0.3, 0.1, 0.0), Eigen::Vector3d(0.1, 0.2, 0.3),
             Eigen::Vector3d(1, 0.2, 0), -0.2, 0.4),
           J("lift", "prismatic", "carriage", "mast", Eigen::Vector3d(0, 0.05, 0.2), k0, kZ, 0, 0.3),
           J("pan", "revolute", "mast", "head", Eigen::Vector3d(0.02, 0, 0.1), k0, kZ),
           J("tilt", "continuous", "head", "eyes", Eigen::Vector3d(0, 0, 0.03), k0, kY),
           J("baseline", "prismatic", "eyes", "right_eye", Eigen::Vector3d(0, -0.05, 0), k0, Eigen::Vector3d(0, -1, 0), 0, 0.1),
           J("left_mount", "fixed", "eyes", "left_optical_frame", Eigen::Vector3d(0.02, 0.05, 0), kOptical, kZ),
           J("right_mount", "fixed", "right_eye", "right_optical_frame", Eigen::Vector3d(0.02, 0, 0), kOptical, kZ)},
          "world",
          {"left_optical_frame", "right_optical_frame"}};
}

// Consecutive parallel axes (exact, anti-parallel, and 0.3° off), which DH's common normal cannot
// handle well.
Case ParallelAxes() {
  return {{J("shoulder", "revolute", "base_link", "l1", Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d(M_PI / 2, 0, 0), kZ),
           J("elbow", "revolute", "l1", "l2", Eigen::Vector3d(0.2, 0, 0), k0, kZ),
           J("wrist", "revolute", "l2", "l3", Eigen::Vector3d(0.15, 0.01, 0.02), Eigen::Vector3d(0.005, 0, 0), kZ),
           J("roll", "revolute", "l3", "l4", Eigen::Vector3d(0.05, 0, 0), k0, -kZ),
           J("cam", "fixed", "l4", "cam_optical_frame", Eigen::Vector3d(0.01, 0.02, 0.03), kOptical, kZ)},
          "base_link",
          {"cam_optical_frame"}};
}

TEST(UrdfImport, PanTilt) {
  const auto [dt, dr] = ImportError(PanTilt(), 200, 1);
  EXPECT_LT(dt, 1e-12);
  EXPECT_LT(dr, 1e-12);
}

TEST(UrdfImport, StereoVergenceSharesPanAndTilt) {
  std::optional<io::HeadFile> loaded;
  const auto [dt, dr] = ImportError(StereoVergence(), 200, 2, &loaded);
  const io::HeadFile& hf = *loaded;
  EXPECT_LT(dt, 1e-12);
  EXPECT_LT(dr, 1e-12);
  // pan and tilt are shared by both cameras: tilt drives one link per vergence joint.
  ASSERT_EQ(hf.head.num_joints(), 4);
  int tilt_links = 0;
  for (const Link& l : hf.head.links()) tilt_links += l.joint == hf.head.FindJoint("tilt");
  EXPECT_EQ(tilt_links, 2);
  EXPECT_EQ(hf.head.chain(0)[0], hf.head.chain(1)[0]);
}

TEST(UrdfImport, PrismaticJointsAndUnitsCarriedOver) {
  std::optional<io::HeadFile> loaded;
  const auto [dt, dr] = ImportError(Prismatic(), 200, 3, &loaded);
  const io::HeadFile& hf = *loaded;
  EXPECT_LT(dt, 1e-12);
  EXPECT_LT(dr, 1e-12);
  const Head& h = hf.head;
  const Joint& lift = h.joints()[h.FindJoint("lift")];
  EXPECT_EQ(lift.type, JointType::kPrismatic);
  EXPECT_NEAR(lift.upper, 300.0, 1e-12);  // 0.3 m
  const Joint& pan = h.joints()[h.FindJoint("pan")];
  EXPECT_NEAR(pan.lower, -1.2, 1e-15);
  EXPECT_NEAR(pan.upper, 1.3, 1e-15);
}

TEST(UrdfImport, ParallelAxesGetTheDocumentedFixedLink) {
  std::optional<io::HeadFile> loaded;
  std::vector<std::string> notes;
  const auto [dt, dr] = ImportError(ParallelAxes(), 200, 4, &loaded, &notes);
  const io::HeadFile& hf = *loaded;
  EXPECT_LT(dt, 1e-12);
  EXPECT_LT(dr, 1e-12);
  // shoulder ∥ elbow ∥ wrist (0.29° off) ∥ roll (anti-parallel): three parallel transitions,
  // each a driven link with d = 0, α = 0 or π and its fixed "_parallel" link.
  int parallel = 0;
  for (const Link& l : hf.head.links())
    if (l.name.find("_parallel") != std::string::npos) {
      ++parallel;
      EXPECT_EQ(l.joint, -1);
      EXPECT_EQ(hf.head.links()[l.parent].nominal.d, 0.0);
    }
  EXPECT_EQ(parallel, 3);
  EXPECT_EQ(notes.size(), 4u);  // 3 parallel + the fixed link from the base (shoulder is along base y)
}

// Random chains: random origins and axes, fixed joints in between, a branch per camera, revolute
// and prismatic joints mixed; the strongest check of the construction.
// Random trees: random origins and axes, fixed joints in between, a branch per camera, revolute
// and prismatic joints mixed; the strongest check of the construction.
Case RandomCase(int trial, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Case c;
  c.base = "b";
  auto random_joint = [&](const std::string& name, const std::string& parent, const std::string& child) {
    const double k = std::uniform_real_distribution<double>(0, 1)(rng);
    const std::string type = k < 0.2 ? "fixed" : k < 0.4 ? "prismatic" : "revolute";
    Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    if (k > 0.8) axis = (k > 0.9 ? kZ : kX);  // axis-aligned and parallel cases too
    SpecJoint j = J(name, type, parent, child, 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng)),
                    M_PI * Eigen::Vector3d(u(rng), u(rng), u(rng)), axis, type == "prismatic" ? -0.1 : -2,
                    type == "prismatic" ? 0.2 : 2);
    if (k > 0.85) j.rpy = k0;  // parallel to the previous axis
    return j;
  };
  const int trunk = 1 + trial % 3;
  std::string at = "b";
  for (int i = 0; i < trunk; ++i) {
    c.joints.push_back(random_joint("t" + std::to_string(i), at, "tl" + std::to_string(i)));
    at = "tl" + std::to_string(i);
  }
  for (int cam = 0; cam < 2; ++cam) {
    std::string a = at;
    for (int i = 0; i < 1 + (trial + cam) % 3; ++i) {
      const std::string n = "c" + std::to_string(cam) + "_" + std::to_string(i);
      c.joints.push_back(random_joint(n, a, n + "_link"));
      a = n + "_link";
    }
    const std::string frame = "cam" + std::to_string(cam) + (cam ? "_optical_frame" : "");
    c.joints.push_back(J("m" + std::to_string(cam), "fixed", a, frame, 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng)),
                         Eigen::Vector3d(u(rng), u(rng), u(rng)), kZ));
    c.frames.push_back(frame);
  }
  return c;
}

TEST(UrdfImport, RandomTrees) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 40; ++trial) {
    const Case c = RandomCase(trial, rng);
    const auto [dt, dr] = ImportError(c, 20, 100 + trial);
    EXPECT_LT(dt, 1e-11) << "trial " << trial;  // mm: 1e-14 m on chains of up to ~1.5 m reach
    EXPECT_LT(dr, 1e-12) << "trial " << trial;
  }
}

// `avs export urdf`: the nominal URDF with the as-built head's origins, parsed again by urdfdom,
// has the as-built head's forward kinematics (composed from urdfdom's model, not from DH).
double ExportError(const Case& c, uint32_t seed, double error_scale, std::string* xml_out = nullptr) {
  const std::string dir = testing::UniqueTempDir("urdf-export");
  const std::string urdf_path = WriteFile(dir, "robot.urdf", testing::UrdfText("robot", c.joints));
  const urdfio::ImportOptions o = OptionsFor(c);
  const std::string head_path = WriteFile(dir, "head.yaml", urdfio::FormatImportedHead(urdfio::ImportUrdf(urdf_path, o), urdf_path, o));
  io::HeadFile hf = io::LoadHeadFile(head_path);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  io::AsBuiltBlock block;
  block.link_errors.resize(hf.head.num_errors());
  for (int k = 0; k < hf.head.num_errors(); ++k)
    block.link_errors[k] = error_scale * n(rng) * (DhIsAngular(k % 4) ? 0.01 : 1.0);  // rad, mm
  for (const Camera& cam : hf.head.cameras()) {
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    d.linear() = Eigen::AngleAxisd(error_scale * 0.02 * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()).toRotationMatrix();
    d.translation() = error_scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
    block.mounts.push_back(cam.link_from_camera * d);
  }
  hf.as_built = block;
  const std::string xml = urdfio::ExportUrdf(urdf_path, o, hf);
  if (xml_out) *xml_out = xml;
  const ::urdf::ModelInterfaceSharedPtr model = ::urdf::parseURDF(xml);
  if (!model) {
    ADD_FAILURE() << "urdfdom cannot parse the export";
    return 1e9;
  }
  const Head ab = hf.ModelForUse();
  KinematicsData data(ab);
  double worst = 0;
  for (int s = 0; s < 50; ++s) {
    Eigen::VectorXd q;
    std::map<std::string, double> qu;
    RandomJoints(ab, rng, &q, &qu);
    ForwardKinematics(ab, q, nullptr, &data);
    for (size_t ci = 0; ci < c.frames.size(); ++ci) {
      Eigen::Isometry3d got = testing::UrdfdomFk(*model, c.base, c.frames[ci], qu);
      if (c.frames[ci].find("_optical_frame") == std::string::npos) got = got * testing::BodyFromOpticalForTest();
      const Eigen::Isometry3d want = BaseFromCamera(ab, data, static_cast<int>(ci));
      worst = std::max({worst, (got.translation() - want.translation()).norm(), (got.linear() - want.linear()).norm()});
    }
  }
  ::testing::Test::RecordProperty("worst_pose_difference", testing::Num17(worst));
  // check_urdf (liburdfdom-tools) accepts it, when installed.
  if (std::system("command -v check_urdf >/dev/null 2>&1") == 0) {
    const std::string out = WriteFile(dir, "exported.urdf", xml);
    EXPECT_EQ(std::system(("check_urdf " + out + " >/dev/null").c_str()), 0);
  }
  std::filesystem::remove_all(dir);
  return worst;
}

TEST(UrdfExport, AsBuiltForwardKinematicsRoundTrip) {
  EXPECT_LT(ExportError(PanTilt(), 21, 1.0), 1e-9);
  EXPECT_LT(ExportError(StereoVergence(), 22, 1.0), 1e-9);
  EXPECT_LT(ExportError(Prismatic(), 23, 1.0), 1e-9);
  EXPECT_LT(ExportError(ParallelAxes(), 24, 1.0), 1e-9);
}

TEST(UrdfExport, RandomTrees) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 20; ++trial) EXPECT_LT(ExportError(RandomCase(trial, rng), 300 + trial, 1.0), 1e-9) << trial;
}

TEST(UrdfExport, NominalHeadGivesTheNominalOrigins) {
  // With no errors the export's FK is the nominal URDF's (origins rewritten, nothing moved).
  std::string xml;
  EXPECT_LT(ExportError(StereoVergence(), 25, 0.0, &xml), 1e-9);
  EXPECT_NE(xml.find("calibrated by `avs export urdf`"), std::string::npos);
}

// Bad input: each error names the file, the line of the element, the element and what was expected.
void ExpectImportError(const Case& c, const std::string& element, const std::string& expected, int line = -1) {
  const std::string dir = testing::UniqueTempDir("urdf-bad");
  const std::string path = WriteFile(dir, "bad.urdf", testing::UrdfText("robot", c.joints));
  const urdfio::ImportOptions o = OptionsFor(c);
  try {
    urdfio::ImportUrdf(path, o);
    ADD_FAILURE() << "no error for " << element;
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find(element), std::string::npos) << m;
    EXPECT_NE(m.find(expected), std::string::npos) << m;
    if (line >= 0) {
      EXPECT_EQ(e.line(), line) << m;
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(UrdfImportErrors, NoPathFromBaseToCamera) {
  Case c = PanTilt();
  c.base = "tilt_link";
  c.joints.push_back(J("other", "fixed", "base_link", "elsewhere", k0, k0, kZ));
  c.frames = {"left_camera_optical_frame", "elsewhere"};
  ExpectImportError(c, "link 'elsewhere'", "no path from the base link 'tilt_link'");
}

TEST(UrdfImportErrors, MimicJoint) {
  Case c = StereoVergence();
  c.joints[3].extra = "    <mimic joint=\"verge_left\" multiplier=\"-1\"/>\n";
  ExpectImportError(c, "joint 'verge_right'", "a <mimic> joint");
}

TEST(UrdfImportErrors, FloatingJoint) {
  Case c = PanTilt();
  c.joints[0].type = "floating";
  ExpectImportError(c, "joint 'pan'", "a floating joint on the chain", 8);  // after the xml, robot and 5 link lines
}

TEST(UrdfImportErrors, ContinuousWithoutLimits) {
  Case c = PanTilt();
  c.joints[1].type = "continuous";
  c.joints[1].limits = false;
  ExpectImportError(c, "joint 'tilt'", "a continuous joint without limits");
}

TEST(UrdfImportErrors, UnknownCameraFrameListsTheLinks) {
  Case c = PanTilt();
  c.frames = {"left_camera_optical_frame", "rigth_camera_optical_frame"};
  ExpectImportError(c, "link 'rigth_camera_optical_frame'", "right_camera_optical_frame");
}

TEST(UrdfImportErrors, NotAUrdf) {
  Case c = PanTilt();
  c.joints.push_back(J("island", "fixed", "island_a", "island_b", k0, k0, kZ));  // urdfdom: two root links
  ExpectImportError(c, "robot", "not a URDF urdfdom can read");
}

// urdfdom links a link to its children with shared_ptrs: joints that are not a tree made a
// shared_ptr cycle it never frees (about 1 KB per input; tests/fuzz/fuzz_urdf ran with its leak
// check off), and a camera frame on a cycle beside the tree made the walk from the camera to the
// base endless, its path text growing without bound (the ~900 MB in 20 s). They are refused
// before urdfdom sees them, naming the joint and its line.
TEST(UrdfImportErrors, JointsThatAreNotATree) {
  Case self = PanTilt();  // a joint whose parent is its own child
  self.joints.push_back(J("loop", "fixed", "tilt_link", "tilt_link", k0, k0, kZ));
  ExpectImportError(self, "joint 'loop'", "its parent and child are the same link 'tilt_link'", 32);
  Case two = PanTilt();  // a cycle beside the tree: urdfdom accepted it, and its links leaked when freed
  two.joints.push_back(J("a_to_b", "fixed", "island_a", "island_b", k0, k0, kZ));
  two.joints.push_back(J("b_to_a", "fixed", "island_b", "island_a", k0, k0, kZ));
  ExpectImportError(two, "joint 'b_to_a'", "the joints form a cycle through link 'island_a'");
  two.frames = {"left_camera_optical_frame", "island_a"};  // a camera in the cycle: the walk to the base never ended
  ExpectImportError(two, "joint 'b_to_a'", "the joints form a cycle through link 'island_a'");
  Case whole = PanTilt();  // the base below its own child: no root link at all
  whole.joints.push_back(J("back", "fixed", "pan_link", "base_link", k0, k0, kZ));
  ExpectImportError(whole, "joint 'back'", "the joints form a cycle through link 'base_link'");
  Case twice = PanTilt();  // a link with two parent joints
  twice.joints.push_back(J("again", "fixed", "base_link", "tilt_link", k0, k0, kZ));
  ExpectImportError(twice, "joint 'again'", "link 'tilt_link' is already the child of joint 'tilt' (line 15)");
}


// A joint name that is not UTF-8 was imported and written into a head file avs then refused
// (tests/fuzz/fuzz_urdf): the URDF is refused at load, naming the line.
TEST(UrdfImport, TextThatIsNotUtf8IsRefusedNamingTheLine) {
  std::ifstream in(std::string(AVS_SOURCE_DIR) + "/datasets/urdf/stereo-head.urdf");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = text.find("<joint name=\"pan\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 17, "<joint name=\"p\xff\xfen\"");
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  const std::string path = ::testing::TempDir() + "/not-utf8.urdf";
  { std::ofstream(path) << text; }
  urdfio::ImportOptions o;
  o.base = "base_link";
  o.camera_frames = {"left_camera_optical_frame", "right_camera_optical_frame"};
  o.focal_length_mm = 15;
  try {
    urdfio::ImportUrdf(path, o);
    FAIL() << "imported a URDF whose text is not UTF-8";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("not valid UTF-8"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avs

// Pose-measurement files (calib/pose_measurements.h): YAML and CSV rows read to the same values in
// internal units; every kind of bad input is an io::InputError naming the file, the line and the
// field; start poses completed from the measurements through the nominal kinematics.
#include "calib/pose_measurements.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "model/io/head_file.h"
#include "model/io/input_error.h"
#include "model/kinematics.h"
#include "model/units.h"
#include "temp_dir.h"

namespace avs {
namespace {

const Head& Triclops() {
  static const io::HeadFile file = io::LoadHeadFile("datasets/heads/triclops.yaml");
  return file.head;
}

class PoseFiles : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::UniqueTempDir("poses"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // The error of loading `text` (as poses.yaml, beside `csv` as rows.csv when given).
  std::string Error(const std::string& text, const std::string& csv = "") {
    if (!csv.empty()) Write("rows.csv", csv);
    const std::string path = Write("poses.yaml", text);
    try {
      LoadPoseMeasurements(path, Triclops());
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "(accepted)";
  }
  std::string dir_;
};

// Two frames: the first with a file-wide σ and a quaternion, the second with its own σ and a
// rotation vector; inches and degrees.
const char* kHeader = R"(units: {length: in, angle: deg}
devices:
  tracker: {link: base, pose: {rotation: {rpy: [0, 0, 180]}, translation: [100, 0, 30]}}
tools:
  nest: {link: 3L, pose: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 2]}}
)";
const char* kFrames = R"(sigma: {position: 0.001, angle: 0.01}
frames:
  - id: a
    joints: {pan: 10, tilt: -5, verge_left: 2, verge_right: -2}
    position: [90, 1, 25]
    quaternion: {w: 0.5, x: 0.5, y: 0.5, z: 0.5}
  - id: b
    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}
    position: [91, 0, 26]
    rotation_vector: [0, 0, 90]
    sigma: {position: 0.002, angle: 0.02}
)";

TEST_F(PoseFiles, YamlReadsToInternalUnits) {
  const std::string path = Write("poses.yaml", std::string(kHeader) + kFrames);
  const PoseMeasurementSet s = LoadPoseMeasurements(path, Triclops());
  ASSERT_EQ(s.num_measurements(), 2);
  ASSERT_EQ(s.devices.size(), 1u);
  EXPECT_EQ(s.devices[0].link, -1);
  EXPECT_EQ(s.tools[0].link, Triclops().FindLink("3L"));
  ASSERT_TRUE(s.tools[0].parent_from_frame.has_value());
  EXPECT_NEAR(s.tools[0].parent_from_frame->translation().z(), 2 * 25.4, 1e-12);
  EXPECT_NEAR(s.devices[0].parent_from_frame->translation().x(), 100 * 25.4, 1e-9);
  const PoseMeasurement& a = s.measurements[0];
  EXPECT_EQ(a.id, "a");
  EXPECT_NEAR(a.joints[0], DegToRad(10), 1e-15);
  EXPECT_NEAR(a.joints[1], DegToRad(-5), 1e-15);
  EXPECT_NEAR((a.device_from_tool.translation() - Eigen::Vector3d(90, 1, 25) * 25.4).norm(), 0, 1e-12);
  // (0.5, 0.5, 0.5, 0.5): 120° about (1,1,1), which maps x → y, y → z, z → x.
  EXPECT_NEAR((a.device_from_tool.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-15);
  EXPECT_NEAR(a.sigma_position, 0.001 * 25.4, 1e-15);
  EXPECT_NEAR(a.sigma_angle, DegToRad(0.01), 1e-15);
  const PoseMeasurement& b = s.measurements[1];
  EXPECT_NEAR((b.device_from_tool.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0, 1e-15);
  EXPECT_NEAR(b.sigma_position, 0.002 * 25.4, 1e-15);
  EXPECT_NEAR(b.sigma_angle, DegToRad(0.02), 1e-15);
  EXPECT_EQ(s.inputs, std::vector<std::string>{path});
}

TEST_F(PoseFiles, CsvRowsReadLikeTheYaml) {
  const std::string yaml = Write("poses.yaml", std::string(kHeader) + kFrames);
  const PoseMeasurementSet ref = LoadPoseMeasurements(yaml, Triclops());
  Write("rows.csv",
        "# exported by a tracker\n"
        "id, pan[deg], tilt[deg], verge_left[deg], verge_right[deg], px[in], py[in], pz[in], rx[deg], ry[deg], rz[deg], "
        "sigma_position[in], sigma_angle[deg]\n"
        "a, 10, -5, 2, -2, 90, 1, 25, 69.2820323027551, 69.2820323027551, 69.2820323027551, 0.001, 0.01\n"
        "\n"
        "b, 0, 0, 0, 0, 91, 0, 26, 0, 0, 90, 0.002, 0.02\r\n");
  const std::string path = Write("poses2.yaml", std::string(kHeader) + "frames_csv: rows.csv\n");
  const PoseMeasurementSet s = LoadPoseMeasurements(path, Triclops());
  ASSERT_EQ(s.num_measurements(), 2);
  EXPECT_EQ(s.inputs.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const PoseMeasurement &m = s.measurements[i], &r = ref.measurements[i];
    EXPECT_EQ(m.id, r.id);
    EXPECT_EQ(m.line, i == 0 ? 3 : 5);
    EXPECT_LT((m.joints - r.joints).norm(), 1e-15);
    EXPECT_LT((m.device_from_tool.matrix() - r.device_from_tool.matrix()).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(m.sigma_position, r.sigma_position);
    EXPECT_DOUBLE_EQ(m.sigma_angle, r.sigma_angle);
  }
  // Quaternion columns and the file-wide σ.
  Write("rows.csv", "id,qw,qx,qy,qz,px[mm],py[mm],pz[mm],pan[rad],tilt[rad],verge_left[rad],verge_right[rad]\n"
                    "z,1,0,0,0,1,2,3,0.1,0.2,0.3,0.4\n");
  const PoseMeasurementSet q =
      LoadPoseMeasurements(Write("poses3.yaml", std::string(kHeader) + "sigma: {position: 0.001, angle: 0.01}\n"
                                                                       "frames_csv: rows.csv\n"),
                           Triclops());
  EXPECT_NEAR(q.measurements[0].joints[3], 0.4, 1e-15);
  EXPECT_NEAR(q.measurements[0].device_from_tool.translation().y(), 2, 1e-15);
  EXPECT_NEAR(q.measurements[0].sigma_position, 0.0254, 1e-15);
}

// A quaternion off unit length by rounding is accepted (and normalised); beyond 1e-4 refused.
TEST_F(PoseFiles, QuaternionNormTolerance) {
  const auto with_q = [&](const std::string& q) {
    return std::string(kHeader) + "sigma: {position: 0.001, angle: 0.01}\nframes:\n  - id: a\n"
           "    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}\n    position: [1, 2, 3]\n"
           "    quaternion: " + q + "\n";
  };
  EXPECT_EQ(Error(with_q("{w: 1.00005, x: 0, y: 0, z: 0}")), "(accepted)");
  EXPECT_EQ(Error(with_q("{w: 0.70711, x: 0, y: 0, z: 0.70711}")), "(accepted)");  // 5 decimals
  const std::string e = Error(with_q("{w: 1.01, x: 0, y: 0, z: 0}"));
  EXPECT_NE(e.find("poses.yaml:11: frames[0].quaternion: not a unit quaternion: |q| = 1.01"), std::string::npos) << e;
  EXPECT_NE(Error(with_q("{w: 0, x: 0, y: 0, z: 0}")).find("not a unit quaternion"), std::string::npos);
  EXPECT_NE(Error(with_q("{w: 1, x: 0, y: 0}")).find("frames[0].quaternion"), std::string::npos);
}

// Each mistake: the message names the file, the line and the field.
TEST_F(PoseFiles, BadYamlInputIsAClearError) {
  const std::string frame_head = "frames:\n  - id: a\n";  // frame on line 6 (after the 5-line header)
  const std::string joints = "    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}\n";
  const std::string pose = "    position: [1, 2, 3]\n    quaternion: {w: 1, x: 0, y: 0, z: 0}\n";
  const std::string sigma = "    sigma: {position: 0.001, angle: 0.01}\n";
  const std::string h = kHeader;
  struct Bad {
    std::string text, expect;
  };
  const std::vector<Bad> bad = {
      {h + frame_head + joints + pose, "poses.yaml:7: frames[0]: no sigma"},
      {h + frame_head + joints + pose + "    sigma: {position: 0, angle: 0.01}\n", "frames[0].sigma.position"},
      {h + frame_head + joints + pose + "    sigma: {position: 0.1, angle: -1}\n", "frames[0].sigma.angle"},
      {h + frame_head + joints + pose + "    sigma: {position: 0.1}\n", "frames[0].sigma"},
      {h + frame_head + pose + sigma, "poses.yaml:7: frames[0].joints: missing required field"},  // no joints
      {h + frame_head + "    joints: {}\n" + pose + sigma,
       "poses.yaml:8: frames[0].joints: no reading for joint 'pan' (every frame needs all 4 joint readings)"},
      {h + frame_head + "    joints: {pan: 0, tilt: 0, verge_left: 0}\n" + pose + sigma,
       "poses.yaml:8: frames[0].joints: no reading for joint 'verge_right'"},
      {h + frame_head + "    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0, roll: 1}\n" + pose + sigma,
       "unknown joint 'roll'"},
      {h + frame_head + joints + pose + sigma + "    tool: probe\n", "frames[0].tool: unknown tool 'probe' (declared: 'nest')"},
      {h + frame_head + joints + pose + sigma + "    device: laser\n", "frames[0].device: unknown device 'laser'"},
      {h + frame_head + joints + pose + sigma + "  - id: a\n" + joints + pose + sigma,
       "poses.yaml:12: id: duplicate frame id 'a' (first at line 7)"},
      {h + frame_head + joints + "    position: [1, .nan, 3]\n    quaternion: {w: 1, x: 0, y: 0, z: 0}\n" + sigma,
       "frames[0].position[1]"},
      {h + frame_head + "    joints: {pan: .inf, tilt: 0, verge_left: 0, verge_right: 0}\n" + pose + sigma,
       "frames[0].joints.pan"},
      {h + frame_head + joints + pose + "    rotation_vector: [0, 0, 1]\n" + sigma, "exactly one of quaternion or rotation_vector"},
      {h + frame_head + joints + "    position: [1, 2, 3]\n" + sigma, "exactly one of quaternion or rotation_vector"},
      {h + frame_head + joints + "    position: [1, 2, 3]\n    rotation_vector: [0, 0, 400]\n" + sigma,
       "more than one turn"},
      {h + frame_head + joints + "    position: [1, 2]\n    rotation_vector: [0, 0, 1]\n" + sigma, "frames[0].position"},
      {h + frame_head + joints + pose + sigma + "    colour: red\n", "colour"},
      {h + "frames: []\n", "poses.yaml:6: frames: no frames"},
      {h, "frames or frames_csv"},
      {"units: {length: mm, angle: deg}\ndevices:\n  t: {link: nowhere}\ntools:\n  n: {link: 3L}\n" + frame_head +
           joints + pose + sigma,
       "poses.yaml:3: devices.t.link: unknown link 'nowhere'"},
      {"units: {length: mm, angle: deg}\ndevices:\n  t: {link: base}\n  u: {link: base}\ntools:\n  n: {link: 3L}\n" +
           frame_head + joints + pose + sigma,
       "frames[0]: no device: the file declares 2 ('t', 'u')"},
      {"units: {length: mm}\ndevices:\n  t: {link: base}\ntools:\n  n: {link: 3L}\n" + frame_head + joints + pose + sigma,
       "units"},
  };
  for (const Bad& b : bad) {
    const std::string e = Error(b.text);
    EXPECT_NE(e.find(b.expect), std::string::npos) << "expected '" << b.expect << "' in: " << e;
    EXPECT_NE(e.find("poses.yaml:"), std::string::npos) << e;
  }
}

TEST_F(PoseFiles, BadCsvInputIsAClearError) {
  const std::string yaml = std::string(kHeader) + "frames_csv: rows.csv\n";
  const std::string cols = "id,pan[deg],tilt[deg],verge_left[deg],verge_right[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz,"
                           "sigma_position[mm],sigma_angle[deg]\n";
  const std::string ok = "a,0,0,0,0,1,2,3,1,0,0,0,0.1,0.01\n";
  struct Bad {
    std::string csv, expect;
  };
  const std::vector<Bad> bad = {
      {cols + "a,0,0,0,0,1,2,3,1.01,0,0,0,0.1,0.01\n", "rows.csv:2: qw, qx, qy, qz: not a unit quaternion"},
      {cols + "a,0,0,0,0,1,2,3,1,0,0,0,0,0.01\n", "rows.csv:2: sigma_position[mm]: expected a number > 0"},
      {cols + "a,0,0,0,0,1,2,3,1,0,0,0,0.1,-0.01\n", "rows.csv:2: sigma_angle[deg]: expected a number > 0"},
      {cols + "a,0,0,0,,1,2,3,1,0,0,0,0.1,0.01\n", "rows.csv:2: verge_right[deg]: expected a number, got ''"},
      {cols + "a,0,0,0,0,nan,2,3,1,0,0,0,0.1,0.01\n", "rows.csv:2: px[mm]: expected a number, got 'nan'"},
      {cols + "a,0,0,0,0,1,inf,3,1,0,0,0,0.1,0.01\n", "rows.csv:2: py[mm]"},
      {cols + "a,0,0,0,0,1,2,3,1,0,0,0,0.1\n", "rows.csv:2: expected 14 fields"},
      {cols + ok + ok, "rows.csv:3: id: duplicate frame id 'a' (first at line 2)"},
      {"id,pan[deg],tilt[deg],verge_left[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz,sigma_position[mm],sigma_angle[deg]\n" +
           std::string("a,0,0,0,1,2,3,1,0,0,0,0.1,0.01\n"),
       "rows.csv:1: header: no column for joint 'verge_right'"},
      {"id,pan[deg],tilt[deg],verge_left[deg],verge_right[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz\n" +
           std::string("a,0,0,0,0,1,2,3,1,0,0,0\n"),
       "rows.csv:1: header: no sigma"},
      {"id,pan[mm],tilt[deg],verge_left[deg],verge_right[deg]\n", "rows.csv:1: header 'pan[mm]': expected an angle unit"},
      {"id,pan[deg],pan[deg]\n", "column given twice"},
      {"pan[deg],id\n", "the first column must be 'id'"},
      {"id,pan,tilt\n", "header 'pan': expected id, device, tool"},
      {cols + ok + "\"b\",0,0,0,0,1,2,3,1,0,0,0,0.1,0.01\n", "rows.csv:3: quoted fields are not supported"},
      {"# nothing but a comment\n", "rows.csv:1: no header line"},
      {cols + ok + "b\xff,0,0,0,0,1,2,3,1,0,0,0,0.1,0.01\n", "rows.csv:3: text is not valid UTF-8 (byte 2"},  // fuzz_poses
      {"id,device,pan[deg],tilt[deg],verge_left[deg],verge_right[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz,"
       "sigma_position[mm],sigma_angle[deg]\na,laser,0,0,0,0,1,2,3,1,0,0,0,0.1,0.01\n",
       "rows.csv:2: device: unknown device 'laser'"},
  };
  for (const Bad& b : bad) {
    const std::string e = Error(yaml, b.csv);
    EXPECT_NE(e.find(b.expect), std::string::npos) << "expected '" << b.expect << "' in: " << e;
  }
  EXPECT_EQ(Error(yaml, cols + ok), "(accepted)");
}

// What is written reads back to the same values (mm and rad: exact numbers).
TEST_F(PoseFiles, WrittenFileReadsBack) {
  const std::string yaml = std::string(kHeader).replace(std::string(kHeader).find("[0, 0, 2]}}"), 11,
                                                       "[0, 0, 2]}, known: true}") + kFrames;
  const PoseMeasurementSet a = LoadPoseMeasurements(Write("poses.yaml", yaml), Triclops());
  EXPECT_TRUE(a.tools[0].known);
  EXPECT_FALSE(a.devices[0].known);
  const PoseMeasurementSet b =
      LoadPoseMeasurements(Write("again.yaml", FormatPoseMeasurements(a, Triclops(), "head.yaml")), Triclops());
  EXPECT_EQ(b.head_path, dir_ + "/head.yaml");
  ASSERT_EQ(b.num_measurements(), a.num_measurements());
  EXPECT_TRUE(b.tools[0].known);
  EXPECT_LT((b.tools[0].parent_from_frame->matrix() - a.tools[0].parent_from_frame->matrix()).norm(), 1e-12);
  EXPECT_LT((b.devices[0].parent_from_frame->matrix() - a.devices[0].parent_from_frame->matrix()).norm(), 1e-12);
  for (int i = 0; i < a.num_measurements(); ++i) {
    const PoseMeasurement &x = a.measurements[i], &y = b.measurements[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.joints, y.joints);
    EXPECT_LT((x.device_from_tool.matrix() - y.device_from_tool.matrix()).norm(), 1e-12);
    EXPECT_EQ(x.sigma_position, y.sigma_position);
    EXPECT_EQ(x.sigma_angle, y.sigma_angle);
  }
  EXPECT_NE(Error("units: {length: mm, angle: deg}\ndevices:\n  t: {link: base, known: true}\ntools:\n  n: {link: 3L}\n"
                  "frames: []\n")
                .find("poses.yaml:3: devices.t.known: a known pose needs its pose"),
            std::string::npos);
}

// A device without a start pose gets the mean of base_from_tool(q)·T_m⁻¹ through the nominal
// kinematics: exact for exact measurements. Neither pose given: a clear error.
TEST_F(PoseFiles, StartPosesFromTheMeasurements) {
  const Head& h = Triclops();
  Eigen::Isometry3d device = Eigen::Isometry3d::Identity();
  device.linear() = Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  device.translation() = Eigen::Vector3d(2400, -300, 500);
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0, 0, 2 * 25.4);
  PoseMeasurementSet set;
  set.path = "synthetic";
  set.devices = {{"tracker", -1, std::nullopt, false, 3}};
  set.tools = {{"nest", h.FindLink("3L"), tool, false, 5}};
  KinematicsData kin(h);
  for (int f = 0; f < 4; ++f) {
    PoseMeasurement m;
    m.id = std::to_string(f);
    m.joints = Eigen::Vector4d(0.1 * f, -0.05 * f, 0.02, -0.03 * f);
    ForwardKinematics(h, m.joints, nullptr, &kin);
    m.device_from_tool = device.inverse() * kin.base_from_link[h.FindLink("3L")] * tool;
    set.measurements.push_back(m);
  }
  const PoseStartPoses start = StartPoses(h, set);
  EXPECT_LT((start.parent_from_device[0].matrix() - device.matrix()).norm(), 1e-9);
  EXPECT_LT((start.parent_from_tool[0].matrix() - tool.matrix()).norm(), 1e-15);
  // The tool from a known device instead.
  set.devices[0].parent_from_frame = device;
  set.tools[0].parent_from_frame.reset();
  EXPECT_LT((StartPoses(h, set).parent_from_tool[0].matrix() - tool.matrix()).norm(), 1e-9);
  set.devices[0].parent_from_frame.reset();
  try {
    StartPoses(h, set);
    ADD_FAILURE() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic:3: devices.tracker: no start pose"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avs

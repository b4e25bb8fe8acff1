// Issue 16: observation files that are impossible are refused at load with file, line and field.
#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "calib/camera_files.h"
#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/identify.h"
#include "calib/identify_input.h"
#include "calib/identify_report.h"
#include "calib/simulate.h"
#include "model/io/plan_file.h"
#include "identify_synthetic.h"
#include "model/io/head_file.h"
#include "model/io/input_error.h"

namespace avs {
namespace {

std::string Seed() {
  std::ifstream in(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/observations.yaml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void ExpectObservationsError(const std::string& from, const std::string& to, const std::string& field) {
  const std::string dir = "/tmp/avs-obs-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml", dir + "/head.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  std::string text = Seed();
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  { std::ofstream(dir + "/obs.yaml") << text; }
  try {
    LoadCaptureForIdentification(dir + "/obs.yaml", calib::DetectOptions{});
    FAIL() << "accepted: " << to;
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(HostileObservations, SeedLoads) {
  const std::string dir = "/tmp/avs-obs-ok-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml", dir + "/head.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  { std::ofstream(dir + "/obs.yaml") << Seed(); }
  EXPECT_EQ(LoadCaptureForIdentification(dir + "/obs.yaml", calib::DetectOptions{})->data.observations.size(), 3u);
}
TEST(HostileObservations, CameraWidthZeroOrNegative) {
  ExpectObservationsError("\"left\": {width: 640", "\"left\": {width: 0", "cameras.left.width");
  ExpectObservationsError("\"left\": {width: 640", "\"left\": {width: -640", "cameras.left.width");
}
TEST(HostileObservations, CornerIndexAndTag) {
  ExpectObservationsError("[0, \"left\", 0, 0,", "[0, \"left\", 0, 99,", "observations[0][3]");
  ExpectObservationsError("[0, \"left\", 0, 0,", "[0, \"left\", -7, 0,", "observations[0][2]");
}
TEST(HostileObservations, DuplicateFrameId) {
  ExpectObservationsError("{id: \"f001\"", "{id: \"f000\"", "frames[1].id");
}
TEST(HostileObservations, ImpossibleLength) {
  ExpectObservationsError("[0, \"right\", 1, 3, 40,", "[0, \"right\", 1, 3, 1e307,", "observations[1][4]");
}

// Issue 16: 40 % of the corners moved by 5-50 px. The robust fit holds, but the headline RMS alone
// does not say that the data are bad: a warning names the share and the threshold (20 %,
// kDownWeightedShareWarning), in the result, the report and the JSON. 5 % moved: no warning.
TEST(HostileIdentify, LargeShareOfDownWeightedCornersIsWarned) {
  static const io::HeadFile triclops = io::LoadHeadFile(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
  for (const double share : {0.05, 0.40}) {
    testing::SyntheticOptions so;
    so.seed = 31;
    so.frames = 30;
    so.outlier_fraction = share;
    so.outlier_min_px = 5, so.outlier_max_px = 50;
    const testing::SyntheticCapture cap = testing::MakeSyntheticCapture(triclops.head, so);
    const IdentificationResult r = IdentifyHead(cap.data, IdentifyOptions{});
    std::string warning;
    for (const std::string& w : r.warnings)
      if (w.find("down-weighted by the robust loss") != std::string::npos) warning = w;
    const double flagged = static_cast<double>(r.down_weighted.size()) / r.num_corners;
    std::printf("%.0f %% moved: %.1f %% down-weighted, RMS %.2f -> %.2f px%s\n", 100 * share, 100 * flagged, r.rms_before,
                r.rms_after, warning.empty() ? "" : ", warned");
    if (share < kDownWeightedShareWarning) {
      EXPECT_LT(flagged, kDownWeightedShareWarning);
      EXPECT_EQ(warning, "");
      continue;
    }
    EXPECT_GT(flagged, kDownWeightedShareWarning);
    ASSERT_NE(warning, "");
    EXPECT_NE(warning.find("more than the 20 % at which avs warns"), std::string::npos) << warning;
    ReportContext ctx;
    ctx.head = &triclops.head;
    ctx.units = triclops.units;
    const std::string report = FormatIdentificationReport(r, cap.data, ctx);
    EXPECT_NE(report.find("warning: " + warning), std::string::npos);
    EXPECT_NE(report.find("a warning above 20 %"), std::string::npos);
    EXPECT_NE(FormatIdentificationJson(r, cap.data, ctx).find("more than the 20 %"), std::string::npos);
  }
}


std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Two entries for the same image in a detections cache: the last one used to win silently.
TEST(HostileDetections, TwoEntriesForOneImageAreAnErrorNamingBothLines) {
  const calib::Dataset d = calib::LoadDataset(std::string(AVS_SOURCE_DIR) + "/datasets/triclops-sim");
  std::string text = ReadText(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/detections.yaml");
  const size_t at = text.find("images/f000-right.png");
  ASSERT_NE(at, std::string::npos);
  // The lines of the two entries, counted in the seed itself (its layout is the cache format's).
  const size_t first = text.find("images/f000-left.png");
  ASSERT_NE(first, std::string::npos);
  const auto line_of = [&](size_t pos) { return 1 + std::count(text.begin(), text.begin() + pos, '\n'); };
  const std::string want = "two entries, at lines " + std::to_string(line_of(first)) + " and " + std::to_string(line_of(at));
  text.replace(at, 21, "images/f000-left.png");
  const std::string path = "/tmp/avs-detections-dup-" + std::to_string(::getpid()) + ".yaml";
  { std::ofstream(path) << text; }
  try {
    calib::LoadDetections(path, d);
    FAIL() << "accepted a cache with two entries for one image";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

// Two "3L": entries in an as-built block: the first used to win silently (issue 16).
TEST(HostileAsBuilt, TwoEntriesForOneLinkAreAnErrorNamingBothLines) {
  std::string text = ReadText(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/as_built.yaml");
  const size_t at = text.find("    \"3R\":\n      dtheta");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 9, "    \"3L\":");
  try {
    io::ParseHeadFile(io::YamlNode::LoadString(text, "as_built.yaml"));
    FAIL() << "accepted two \"3L\" entries";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 62) << e.what();
    EXPECT_NE(std::string(e.what()).find("duplicate key (first given at line 57"), std::string::npos) << e.what();
  }
}


// An observations file in mm that says `units: {length: m}` (issue 16: dd[2L] = -5515 in, exit 0):
// the identified lengths no head can have are warned about, naming the field and the units.
TEST(HostileIdentify, LengthsAThousandTimesOffAreWarnedNamingTheField) {
  static const io::HeadFile triclops = io::LoadHeadFile(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml");
  testing::SyntheticOptions so;
  so.seed = 7;
  so.frames = 20;
  const testing::SyntheticCapture cap = testing::MakeSyntheticCapture(triclops.head, so);
  const std::string dir = "/tmp/avs-units-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml", dir + "/head.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  const std::string text = FormatObservationsFile(cap.data, "head.yaml");
  for (const std::string unit : {"mm", "m"}) {
    std::string t = text;
    const size_t at = t.find("units: {length: mm");
    ASSERT_NE(at, std::string::npos);
    t.replace(at, 18, "units: {length: " + unit);
    { std::ofstream(dir + "/obs.yaml") << t; }
    const auto input = LoadCaptureForIdentification(dir + "/obs.yaml", calib::DetectOptions{});
    const IdentificationResult r = IdentifyHead(input->data, IdentifyOptions{});
    std::vector<std::string> warned;
    for (const std::string& w : r.warnings)
      if (w.find("check the units") != std::string::npos) warned.push_back(w);
    if (unit == "mm") {
      EXPECT_TRUE(warned.empty()) << warned.front();
      continue;
    }
    ASSERT_FALSE(warned.empty()) << "units: m accepted without a word";
    bool named = false;
    for (const std::string& w : warned) {
      std::printf("%s\n", w.c_str());
      named = named || w.rfind("dd[", 0) == 0 || w.rfind("dr[", 0) == 0 || w.rfind("mount[", 0) == 0 ||
              w.rfind("target:", 0) == 0;
    }
    EXPECT_TRUE(named);
  }
  std::filesystem::remove_all(dir);
}


// The remaining out-of-range values, each refused at load naming its field (they used to
// be truncated to int or accepted): a simulation's supersample 2^32, image width 2^32 + 640 and
// 1e18 frames, a part quantity of 1e18, 2^31 and 2^32.
TEST(HostileValues, OutOfRangeNumbersAreRefusedNamingTheField) {
  const std::string src = AVS_SOURCE_DIR;
  const std::string dir = "/tmp/avs-values-" + std::to_string(::getpid());
  for (const char* d : {"heads", "targets", "plans", "sim"}) std::filesystem::create_directories(dir + "/" + d);
  std::filesystem::copy_file(src + "/datasets/heads/triclops.yaml", dir + "/heads/triclops.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(src + "/datasets/targets/triclops-6x8.yaml", dir + "/targets/triclops-6x8.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(src + "/datasets/plans/triclops-table1.yaml", dir + "/plans/triclops-table1.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  const std::string sim = ReadText(src + "/datasets/triclops-sim/simulation.yaml");
  struct Case {
    std::string from, to, field;
  };
  for (const Case& c : {Case{"supersample: 4", "supersample: 4294967296", "render.supersample"},
                        Case{"image_size: [640, 480]", "image_size: [4294967936, 480]", "cameras[0].image_size[0]"},
                        Case{"frames: 45", "frames: 1e18", "frames"}}) {
    std::string t = sim;
    const size_t at = t.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    t.replace(at, c.from.size(), c.to);
    { std::ofstream(dir + "/sim/simulation.yaml") << t; }
    try {
      calib::LoadSimulationConfig(dir + "/sim/simulation.yaml");
      ADD_FAILURE() << "accepted " << c.to;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
    }
  }
  const io::HeadFile head = io::LoadHeadFile(src + "/datasets/heads/triclops.yaml");
  const std::string plan = ReadText(src + "/datasets/plans/triclops-table1.yaml");
  for (const char* q : {"1e18", "2147483648", "4294967296"}) {
    std::string t = plan;
    const std::string from = "links: [\"1\"]}";
    const size_t at = t.find(from);
    ASSERT_NE(at, std::string::npos);
    t.replace(at, from.size(), std::string("links: [\"1\"], quantity: ") + q + "}");
    try {
      io::ParsePlanFile(io::YamlNode::LoadString(t, "plan.yaml"), head.head);
      ADD_FAILURE() << "accepted quantity " << q;
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.field(), "parts[0].quantity") << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}


// An OpenCV camera file asking for a 5 x 1000000000 matrix: OpenCV allocated 85 GB before reading
// it (tests/fuzz/fuzz_camera_file). Refused, naming the field.
TEST(HostileCameraFile, HugeOpenCvMatrixIsRefusedBeforeAllocating) {
  const std::string path = "/tmp/avs-camera-huge-" + std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream(path) << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
                           "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 905.2, 0., 321.4, 0., 903.6, 238.2, 0., 0., 1. ]\n"
                           "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1000000000\n   dt: d\n"
                           "   data: [ -0.16, 0.09, 6e-4, -4e-4, 0. ]\n";
  }
  try {
    calib::LoadCameraFile(path);
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), "distortion_coefficients") << e.what();
  }
  std::filesystem::remove(path);
}

// OpenCV's YAML camera files are read by avs's own YAML reader, not cv::FileStorage, whose
// parser (OpenCV 4.6) crashed on malformed files (tests/fuzz/fuzz_camera_file). So the rules of
// every other file hold for them, with file, line and field: duplicate keys, UTF-8, strict
// numbers, matrix sizes. `from` -> `to` in the shipped sample.
// `edits` (from -> to, in order) applied to the shipped sample opencv.<extension>; the file must
// be refused with that line (-1: any), field and words.
void ExpectOpenCvError(const std::string& extension, const std::vector<std::pair<std::string, std::string>>& edits,
                       int line, const std::string& field, const std::string& what) {
  std::ifstream in(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/camera_files/opencv." + extension);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& [from, to] : edits) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const std::string path = "/tmp/avs-camera-" + std::to_string(::getpid()) + "." + extension;
  { std::ofstream(path) << text; }
  try {
    calib::LoadCameraFile(path);
    ADD_FAILURE() << "accepted " << edits[0].second;
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), path) << e.what();
    if (line >= 0) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}
void ExpectOpenCvYamlError(const std::string& from, const std::string& to, int line, const std::string& field,
                           const std::string& what) {
  ExpectOpenCvError("yaml", {{from, to}}, line, field, what);
}

TEST(HostileCameraFile, OpenCvYamlFollowsTheRulesOfEveryFile) {
  ExpectOpenCvYamlError("image_height: 480\n", "image_height: 480\nimage_width: 320\n", 5, "image_width",
                        "duplicate key (first given at line 3");
  ExpectOpenCvYamlError("image_width: 640", "image_width: 6.4e2", 3, "image_width", "integer");
  ExpectOpenCvYamlError("image_width: 640", "image_width: 4294967936", 3, "image_width", "");
  ExpectOpenCvYamlError("image_width: 640", "camera_name: l\xff\nimage_width: 640", 3, "camera_name", "not valid UTF-8");
  ExpectOpenCvYamlError("0., 3.2140000000000001e+02", "0., 0x1p8", 9, "camera_matrix.data[2]", "");
  ExpectOpenCvYamlError("0., 3.2140000000000001e+02", "0., 1e400", 9, "camera_matrix.data[2]", "");
  ExpectOpenCvYamlError("   dt: d\n   data: [ 9.05", "   dt: u\n   data: [ 9.05", 8, "camera_matrix.dt", "expected dt: d");
  ExpectOpenCvYamlError("0., 0., 1. ]", "0., 0. ]", 9, "camera_matrix.data", "expected rows × cols = 9 numbers, got 8");
  ExpectOpenCvYamlError("   rows: 3\n   cols: 3\n", "   rows: 3\n   cols: 3\n   step: 1\n", 8, "camera_matrix.step", "unknown field");
  ExpectOpenCvYamlError("9.0520000000000005e+02, 0., 3.2", "9.0520000000000005e+02, 0.5, 3.2", 5, "camera_matrix", "skew");
  ExpectOpenCvYamlError("distortion_coefficients:", "distortion_coefficientz:", -1, "distortion_coefficients", "missing");
}

// OpenCV's XML camera files are read with expat and avs's own rules, not cv::FileStorage (whose
// XML parser SEGVs on malformed files: CI's fuzz run of 2026-12-24). The same rules as the YAML,
// with the element's line: duplicates, strict numbers, matrix sizes, UTF-8; and no DOCTYPE.
void ExpectOpenCvXmlError(const std::vector<std::pair<std::string, std::string>>& edits, int line, const std::string& field,
                          const std::string& what) {
  ExpectOpenCvError("xml", edits, line, field, what);
}
void ExpectOpenCvXmlError(const std::string& from, const std::string& to, int line, const std::string& field,
                          const std::string& what) {
  ExpectOpenCvXmlError({{from, to}}, line, field, what);
}

TEST(HostileCameraFile, OpenCvXmlFollowsTheRulesOfEveryFile) {
  ExpectOpenCvXmlError("<image_height>480</image_height>\n", "<image_height>480</image_height>\n<image_width>320</image_width>\n",
                       5, "image_width", "given twice, at lines 3 and 5");
  ExpectOpenCvXmlError("<image_width>640<", "<image_width>6.4e2<", 3, "image_width", "integer");
  ExpectOpenCvXmlError("<image_width>640<", "<image_width>4294967936<", 3, "image_width", "from 1 to 100000");
  ExpectOpenCvXmlError("<camera_name>left<", "<camera_name>l\xff<", 5, "", "not well-formed");
  ExpectOpenCvXmlError("905.2 0. 321.4", "905.2 0. 0x1p8", 8, "camera_matrix.data", "expected a number, got '0x1p8'");
  ExpectOpenCvXmlError("905.2 0. 321.4", "905.2 0. 1e400", 8, "camera_matrix.data", "expected a number");
  ExpectOpenCvXmlError("<dt>d</dt>\n  <data>905.2", "<dt>u</dt>\n  <data>905.2", 7, "camera_matrix.dt", "expected d (double)");
  ExpectOpenCvXmlError("0. 0. 1.</data>", "0. 0.</data>", 8, "camera_matrix.data", "expected rows × cols = 9 numbers, got 8");
  ExpectOpenCvXmlError("<rows>3</rows><cols>3</cols><dt>d</dt>\n  <data>905.2",
                       "<rows>3</rows><cols>3</cols><step>1</step><dt>d</dt>\n  <data>905.2", 7, "camera_matrix.step", "unknown element");
  ExpectOpenCvXmlError("<rows>5</rows><cols>1</cols>", "<rows>5</rows><cols>1000000000</cols>", 10,
                       "distortion_coefficients.cols", "from 1 to 16");
  ExpectOpenCvXmlError("905.2 0. 321.4", "905.2 0.5 321.4", 6, "camera_matrix", "skew");
  ExpectOpenCvXmlError("<camera_matrix type_id=\"opencv-matrix\">", "<camera_matrix>", 6, "camera_matrix", "type_id");
  ExpectOpenCvXmlError({{"<distortion_coefficients type_id", "<distortion_coefficientz type_id"},
                        {"</distortion_coefficients>", "</distortion_coefficientz>"}},
                       -1, "distortion_coefficients", "missing");
  ExpectOpenCvXmlError("</distortion_coefficients>", "</distortion_coefficientz>", 11, "", "not well-formed XML: mismatched tag");
  ExpectOpenCvXmlError({{"<opencv_storage>", "<storage>"}, {"</opencv_storage>", "</storage>"}}, 2, "",
                       "expected <opencv_storage>");
  // Entity expansion ("billion laughs") and external entities never start: no DOCTYPE at all.
  ExpectOpenCvXmlError("<?xml version=\"1.0\"?>\n",
                       "<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;\">]>", 2, "",
                       "DOCTYPE is not allowed");
  std::string deep;
  for (int i = 0; i < 20; ++i) deep += "<a>";
  ExpectOpenCvXmlError("<image_width>640</image_width>", deep, 3, "", "nested deeper than 8");
}

// Files that made OpenCV 4.6's FileStorage abort or crash the process: YAML with a key left empty
// inside a matrix (std::length_error thrown through its own error handling; found by fuzzing
// FileStorage directly on the seeds), and XML it SEGVs on (a NUL in the declaration, a declaration
// inside an element, a cut-off declaration: CI's fuzz run of 2026-12-24) or accepted with a name
// that is not UTF-8. avs reads both syntaxes itself, so each is one InputError naming the file and
// its line, in avs's words.
TEST(HostileCameraFile, FilesThatCrashedOpenCvAreInputErrors) {
  int seen = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(AVS_SOURCE_DIR) + "/tests/fuzz/seeds/camera_files")) {
    const std::string name = f.path().filename().string();
    if (name.rfind("opencv-crash-", 0) != 0 && name.rfind("opencv-xml-", 0) != 0) continue;
    ++seen;
    try {
      calib::LoadCameraFile(f.path().string());
      ADD_FAILURE() << "accepted " << f.path();
    } catch (const io::InputError& e) {
      EXPECT_EQ(e.file(), f.path().string()) << e.what();
      EXPECT_GT(e.line(), 0) << e.what();
      EXPECT_EQ(std::string(e.what()).find("OpenCV("), std::string::npos) << e.what();
    }
  }
  EXPECT_GE(seen, 7);
}

}  // namespace
}  // namespace avs

// Every loader mistake gets file, line and field; nothing is silently defaulted.
#include "model/io/head_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>


#include "model/io/plan_file.h"
#include "model/units.h"

namespace avs::io {
namespace {

const char* kHead = R"(name: two-link
units: {length: mm, angle: deg}
joints:
  - {name: pan, type: revolute, min: -90, max: 90}
  - {name: slide, type: prismatic, min: 0, max: 100}
links:
  - {name: a, parent: base, joint: pan, theta: 0, d: 10, r: 0, alpha: 90}
  - {name: b, parent: a, joint: slide, theta: 0, d: 0, r: 25.4, alpha: 0}
cameras:
  - name: cam
    link: b
    focal_length: 8
    mount:
      rotation: {rpy: [0, 90, 0]}
      translation: [0, 0, 5]
)";

HeadFile Parse(const std::string& text) { return ParseHeadFile(YamlNode::LoadString(text, "h.yaml")); }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

// Expects an InputError whose message starts "h.yaml:<line>: <field>" and contains `what`.
void ExpectError(const std::string& text, int line, const std::string& field, const std::string& what) {
  try {
    Parse(text);
    FAIL() << "no error for: " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "h.yaml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(HeadFile, LoadsAndConvertsUnits) {
  const HeadFile hf = Parse(kHead);
  ASSERT_EQ(hf.head.num_links(), 2);
  EXPECT_NEAR(hf.head.links()[0].nominal.alpha, kPi / 2, 1e-15);
  EXPECT_NEAR(hf.head.joints()[0].lower, -kPi / 2, 1e-15);
  EXPECT_EQ(hf.head.joints()[1].type, JointType::kPrismatic);
  EXPECT_NEAR(hf.head.joints()[1].upper, 100, 1e-15);
  EXPECT_EQ(hf.head.links()[1].parent, 0);
  EXPECT_NEAR(hf.head.cameras()[0].link_from_camera.translation().z(), 5, 1e-15);
  // rpy (0, 90°, 0): the camera's z axis is the link's −x... Rot_y(90°)·z = +x.
  EXPECT_NEAR((hf.head.cameras()[0].link_from_camera.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
  // Inches: the same file in inches scales lengths by 25.4.
  const HeadFile inches = Parse(Replace(kHead, "length: mm", "length: in"));
  EXPECT_NEAR(inches.head.links()[1].nominal.r, 25.4 * 25.4, 1e-9);
}

TEST(HeadFile, LinksMayComeInAnyOrder) {
  std::string text = kHead;
  text = Replace(text, "  - {name: a, parent: base, joint: pan, theta: 0, d: 10, r: 0, alpha: 90}\n", "");
  text = Replace(text, "  - {name: b, parent: a,", "  - {name: a, parent: base, joint: pan, theta: 0, d: 10, r: 0, alpha: 90}\n  - {name: b, parent: a,");
  const HeadFile a = Parse(text);
  std::string reversed = kHead;
  reversed = Replace(reversed, "  - {name: a, parent: base, joint: pan, theta: 0, d: 10, r: 0, alpha: 90}\n  - {name: b, parent: a, joint: slide, theta: 0, d: 0, r: 25.4, alpha: 0}\n",
                     "  - {name: b, parent: a, joint: slide, theta: 0, d: 0, r: 25.4, alpha: 0}\n  - {name: a, parent: base, joint: pan, theta: 0, d: 10, r: 0, alpha: 90}\n");
  const HeadFile b = Parse(reversed);
  EXPECT_EQ(b.head.links()[0].name, "a");
  EXPECT_EQ(b.head.links()[1].parent, 0);
}

TEST(HeadFile, MissingField) { ExpectError(Replace(kHead, ", d: 10, r: 0", ", r: 0"), 7, "links[0].d", "missing required field"); }
TEST(HeadFile, WrongType) { ExpectError(Replace(kHead, "alpha: 90}", "alpha: ninety}"), 7, "links[0].alpha", "expected a number, got 'ninety'"); }
TEST(HeadFile, UnknownLink) { ExpectError(Replace(kHead, "link: b", "link: c"), 11, "cameras[0].link", "unknown link 'c'"); }
TEST(HeadFile, UnknownParent) { ExpectError(Replace(kHead, "parent: a,", "parent: z,"), 8, "links[1].parent", "unknown parent link 'z'"); }
TEST(HeadFile, UnknownJoint) { ExpectError(Replace(kHead, "joint: slide", "joint: slid"), 8, "links[1].joint", "unknown joint 'slid'"); }
TEST(HeadFile, ReversedJointLimits) { ExpectError(Replace(kHead, "min: -90, max: 90", "min: 90, max: -90"), 4, "joints[0]", "joint limits reversed"); }
TEST(HeadFile, UnitMissing) { ExpectError(Replace(kHead, "units: {length: mm, angle: deg}", "units: {length: mm}"), 2, "units.angle", "missing required field"); }
TEST(HeadFile, UnknownUnit) { ExpectError(Replace(kHead, "length: mm", "length: furlong"), 2, "units.length", "unknown length unit 'furlong'"); }
TEST(HeadFile, UnknownKeyIsATypo) { ExpectError(Replace(kHead, "alpha: 90}", "alpha: 90, alhpa: 1}"), 7, "links[0].alhpa", "unknown field"); }
TEST(HeadFile, Cycle) {
  ExpectError(Replace(Replace(kHead, "parent: base", "parent: b"), "", ""), 7, "links[0].parent", "cycle");
}
TEST(HeadFile, SyntaxError) { ExpectError(Replace(kHead, "  - {name: pan,", "  - {name: pan,, ]"), 4, "", "YAML syntax error"); }
TEST(HeadFile, NotARotation) {
  ExpectError(Replace(kHead, "rotation: {rpy: [0, 90, 0]}", "rotation: {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}"), 14,
              "cameras[0].mount.rotation.matrix", "not a rotation matrix");
}
TEST(HeadFile, NegativeFocalLength) { ExpectError(Replace(kHead, "focal_length: 8", "focal_length: -8"), 12, "cameras[0].focal_length", "greater than zero"); }

TEST(HeadFile, ShippedTriclopsLoads) {
  const HeadFile hf = LoadHeadFile("datasets/heads/triclops.yaml");
  EXPECT_EQ(hf.head.num_links(), 5);
  EXPECT_EQ(hf.head.chain(0), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(hf.head.chain(1), (std::vector<int>{0, 2, 4}));
  EXPECT_NEAR(hf.head.cameras()[0].focal_length, 0.59 * 25.4, 1e-12);
  ASSERT_TRUE(hf.study);
  EXPECT_EQ(hf.study->axes.size(), 2u);
  EXPECT_NEAR(hf.study->image_points[0].x(), -0.2 * 25.4, 1e-12);
}

TEST(HeadFile, UnreadableFile) { EXPECT_THROW(LoadHeadFile("/nonexistent/head.yaml"), IoError); }

// ---- tolerance plans -------------------------------------------------------------------------

const char* kPlans = R"(units: {length: mm, angle: deg}
features:
  dtheta: {cost_model: none, manufacturing: false}
  dd: {cost_model: average, manufacturing: true}
  dr: {cost_model: hole, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}
parts:
  - {name: base, links: [a]}
  - {name: arm, links: [b], quantity: 2}
plans:
  - name: p
    tolerances:
      base: {dtheta: 0.1, dd: 0.05, dr: 0.05, dalpha: 0.1}
      arm: {dtheta: 0.1, dd: 0.05, dr: 0.05, dalpha: 0.1}
)";

void ExpectPlanError(const std::string& text, int line, const std::string& field, const std::string& what) {
  const HeadFile hf = Parse(kHead);
  try {
    ParsePlanFile(YamlNode::LoadString(text, "p.yaml"), hf.head);
    FAIL() << "no error for: " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(PlanFile, Loads) {
  const HeadFile hf = Parse(kHead);
  const PlanFile pf = ParsePlanFile(YamlNode::LoadString(kPlans, "p.yaml"), hf.head);
  ASSERT_EQ(pf.plans.size(), 1u);
  const Eigen::VectorXd t = pf.plans[0].ToleranceVector(hf.head);
  EXPECT_NEAR(t[kTheta], DegToRad(0.1), 1e-15);
  EXPECT_NEAR(t[4 + kD], 0.05, 1e-15);
  EXPECT_EQ(pf.plans[0].parts[1].quantity, 2);
}
TEST(PlanFile, NegativeTolerance) { ExpectPlanError(Replace(kPlans, "base: {dtheta: 0.1", "base: {dtheta: -0.1"), 13, "plans[0].tolerances.base.dtheta", "must not be negative"); }
TEST(PlanFile, UnknownLink) { ExpectPlanError(Replace(kPlans, "links: [b]", "links: [q]"), 9, "parts[1].links[0]", "unknown link 'q'"); }
TEST(PlanFile, LinkInNoPart) { ExpectPlanError(Replace(kPlans, "  - {name: arm, links: [b], quantity: 2}\n", ""), 8, "parts", "link 'b' belongs to no part"); }
TEST(PlanFile, MissingTolerance) { ExpectPlanError(Replace(kPlans, "arm: {dtheta: 0.1, dd: 0.05,", "arm: {dtheta: 0.1,"), 14, "plans[0].tolerances.arm.dd", "missing required field"); }
// Found by fuzz_optimize_plan (ASan heap-buffer-overflow): a link listed twice in one part
// named "the part it already belongs to" from past the end of the parts read so far.
TEST(PlanFile, LinkListedTwiceInOnePart) {
  ExpectPlanError(Replace(kPlans, "links: [b]", "links: [b, b]"), 9, "parts[1].links[1]", "link 'b' is listed twice in this part");
}
TEST(PlanFile, UnknownCostModel) { ExpectPlanError(Replace(kPlans, "cost_model: hole", "cost_model: drill"), 5, "features.dr.cost_model", "unknown cost model 'drill'"); }
TEST(PlanFile, UnknownPart) { ExpectPlanError(Replace(kPlans, "      arm: {", "      leg: {"), 14, "plans[0].tolerances.leg", "unknown part 'leg'"); }

// Plans written by FormatPlanFile read back to the same tolerances (used by avs optimize).
TEST(PlanFile, RoundTrip) {
  const HeadFile hf = LoadHeadFile("datasets/heads/triclops.yaml");
  const PlanFile pf = LoadPlanFile("datasets/plans/triclops-table1.yaml", hf.head);
  const std::string text = FormatPlanFile(pf.plans, hf.head, pf.units, "round trip");
  const PlanFile back = ParsePlanFile(YamlNode::LoadString(text, "rt.yaml"), hf.head);
  ASSERT_EQ(back.plans.size(), pf.plans.size());
  for (size_t i = 0; i < pf.plans.size(); ++i) {
    EXPECT_LT((back.plans[i].ToleranceVector(hf.head) - pf.plans[i].ToleranceVector(hf.head)).norm(), 1e-12);
    EXPECT_NEAR(ComputePlanCost(back.plans[i]).total, ComputePlanCost(pf.plans[i]).total, 1e-9);
  }
}

// ---- issue 16: one validation layer (duplicates, ranges, unit overflow, names) ---------------

TEST(HeadFile, DuplicateKeyNamesBothLines) {
  // yaml-cpp alone keeps the first `alpha` silently.
  ExpectError(Replace(kHead, "alpha: 90}", "alpha: 90,\n      alpha: 0}"), 8, "links[0].alpha", "first given at line 7");
}
TEST(HeadFile, SecondLinksBlockIsADuplicate) {
  ExpectError(std::string(kHead) + "links: []\n", 16, "links", "duplicate key (first given at line 6");
}
TEST(HeadFile, LengthOverflowingOnUnitConversion) {
  // 1e307 in = 2.5e308 mm: infinite once converted; refused with the field named.
  ExpectError(Replace(Replace(kHead, "length: mm", "length: in"), "d: 10,", "d: 1e307,"), 7, "links[0].d", "out of range");
}
TEST(HeadFile, FocalLengthBeyondPhysicalLimit) {
  ExpectError(Replace(kHead, "focal_length: 8", "focal_length: 1e308"), 12, "cameras[0].focal_length", "out of range");
  ExpectError(Replace(kHead, "focal_length: 8", "focal_length: 1e-9"), 12, "cameras[0].focal_length", "0.001 mm to 100 m");
}
TEST(HeadFile, SubnormalIsANumber) {
  const HeadFile hf = Parse(Replace(kHead, "theta: 0, d: 10", "theta: 0, d: 4.9e-324"));  // mm: no conversion
  EXPECT_EQ(hf.head.links()[0].nominal.d, 4.9e-324);
}
TEST(HeadFile, InvalidUtf8NameRefusedAtLoad) {
  ExpectError(Replace(kHead, "name: two-link", "name: two-\xff-link"), 1, "name", "not valid UTF-8");
}
TEST(HeadFile, ForeignFileIsNotEchoed) {
  try {
    Parse("root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\nbin:x:2:2:bin:/bin:/usr/sbin/nologin\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 120u) << e.what();
    EXPECT_EQ(std::string(e.what()).find("nologin"), std::string::npos) << e.what();
  }
}
TEST(HeadFile, NotARegularFile) {
  EXPECT_THROW(LoadHeadFile("/tmp"), IoError);
  EXPECT_THROW(LoadHeadFile("/dev/zero"), IoError);
  const std::string fifo = "/tmp/avs-head-fifo-" + std::to_string(::getpid());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(LoadHeadFile(fifo), IoError);  // and does not block
  ::unlink(fifo.c_str());
}
TEST(HeadFile, AliasBombRefused) {
  std::string t = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  for (char c = 'b'; c <= 'k'; ++c) {
    const std::string p(1, static_cast<char>(c - 1));
    t += std::string(1, c) + ": &" + std::string(1, c) + " [*" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p +
         ", *" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p + "]\n";
  }
  try {
    YamlNode::LoadString(t, "bomb.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("aliases"), std::string::npos) << e.what();
  }
}

TEST(PlanFile, QuantityBeyondIntIsRefusedNotTruncated) {
  for (const char* q : {"2147483648", "4294967296", "1000000000000000000"})
    ExpectPlanError(Replace(kPlans, "quantity: 2", std::string("quantity: ") + q), 9, "parts[1].quantity", "expected an integer from 1");
}
TEST(PlanFile, ToleranceBeyondPhysicalLimit) {
  ExpectPlanError(Replace(kPlans, "base: {dtheta: 0.1, dd: 0.05", "base: {dtheta: 0.1, dd: 1e307"), 13, "plans[0].tolerances.base.dd", "out of range");
  ExpectPlanError(Replace(kPlans, "base: {dtheta: 0.1", "base: {dtheta: 1e307"), 13, "plans[0].tolerances.base.dtheta", "out of range");
}
TEST(PlanFile, DuplicatePartEntry) {
  ExpectPlanError(Replace(kPlans, "      arm: {dtheta: 0.1, dd: 0.05, dr: 0.05, dalpha: 0.1}\n",
                          "      arm: {dtheta: 0.1, dd: 0.05, dr: 0.05, dalpha: 0.1}\n      arm: {dtheta: 0.2, dd: 0.05, dr: 0.05, dalpha: 0.1}\n"),
                  15, "plans[0].tolerances.arm", "first given at line 14");
}
// Names with quotes, colons, backslashes, tabs and unicode, and numbers at full precision,
// read back as themselves (issue 10, defect 3).
TEST(PlanFile, NamesAndNumbersRoundTrip) {
  const HeadFile hf = Parse(kHead);
  PlanFile pf = ParsePlanFile(YamlNode::LoadString(kPlans, "p.yaml"), hf.head);
  TolerancePlan plan = pf.plans[0];
  plan.name = "plan \"A\": v2 \\ tab\there";
  plan.description = "naïve: 'quoted' \"double\" # not a comment\nsecond line";
  plan.parts[0].name = "base: \"x\"";
  plan.parts[0].features[1].tolerance = 0.1 + 1e-13;  // needs 17 significant digits
  const std::string text = FormatPlanFile({plan}, hf.head, pf.units, "round trip");
  const PlanFile back = ParsePlanFile(YamlNode::LoadString(text, "rt.yaml"), hf.head);
  ASSERT_EQ(back.plans.size(), 1u);
  EXPECT_EQ(back.plans[0].name, plan.name);
  EXPECT_EQ(back.plans[0].description, plan.description);
  EXPECT_EQ(back.plans[0].parts[0].name, plan.parts[0].name);
  EXPECT_EQ(back.plans[0].parts[0].features[1].tolerance, plan.parts[0].features[1].tolerance);
}

}  // namespace
}  // namespace avs::io

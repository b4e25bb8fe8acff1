// The as-built block of a head file: target pose and intrinsics with σ (model/io/head_file.h),
// written by head_writer.cc and read back exactly; names that need quoting survive; mistakes are
// reported with file, line and field; the head-file rule (HeadFile::ModelForUse).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "model/io/head_file.h"
#include "model/io/head_writer.h"
#include "model/io/input_error.h"

namespace avs::io {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void ReplaceAll(std::string* s, const std::string& from, const std::string& to) {
  for (size_t p = 0; (p = s->find(from, p)) != std::string::npos; p += to.size()) s->replace(p, from.size(), to);
}

// TRICLOPS with a camera and a link renamed to strings YAML would misread unquoted.
const std::string kCameraName = "le\"ft: caméra #1 \\ ü";
const std::string kLinkName = "3L: ö 'q' [x]";

std::string StrangeTriclopsText() {
  std::string text = ReadText("datasets/heads/triclops.yaml");
  ReplaceAll(&text, "name: left", "name: " + YamlQuote(kCameraName));
  ReplaceAll(&text, "\"3L\"", YamlQuote(kLinkName));
  return text;
}

AsBuiltBlock RandomBlock(const Head& head, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  AsBuiltBlock b;
  const int ne = head.num_errors();
  b.link_errors.resize(ne);
  b.link_error_sigma.resize(ne);
  b.determined.assign(ne, true);
  for (int k = 0; k < ne; ++k) {
    b.link_errors[k] = 0.01 * u(rng);
    b.link_error_sigma[k] = 0.001 * (1.5 + u(rng));
  }
  b.determined[3] = false, b.link_error_sigma[3] = std::nan("");
  for (int c = 0; c < head.num_cameras(); ++c) {
    Eigen::Isometry3d m = head.cameras()[c].link_from_camera;
    m.rotate(Eigen::AngleAxisd(0.01 * u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized()));
    m.translation() += Eigen::Vector3d(u(rng), u(rng), u(rng));
    b.mounts.push_back(m);
  }
  AsBuiltTarget t;
  t.base_from_target.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(u(rng), u(rng), 1).normalized()).toRotationMatrix();
  t.base_from_target.translation() = Eigen::Vector3d(1000 * u(rng), 100 * u(rng), 100 * u(rng));
  for (int i = 0; i < 6; ++i) t.sigma[i] = i < 3 ? 0.1 * (1.5 + u(rng)) : 0.001 * (1.5 + u(rng));
  t.sigma[4] = std::nan("");  // not determined
  b.target = t;
  for (int c = 0; c < head.num_cameras(); ++c) {
    AsBuiltIntrinsics k;
    k.estimated = c == 0;
    k.width = 640 + c, k.height = 480;
    k.values = {900 + u(rng), 899 + u(rng), 320 + u(rng), 240 + u(rng), 0.1 * u(rng), 0.01 * u(rng),
                1e-4 * u(rng), 1e-4 * u(rng), 1e-3 * u(rng)};
    if (k.estimated)
      for (int i = 0; i < kAsBuiltIntrinsicsSize; ++i) k.sigma[i] = 0.01 * (1.5 + u(rng));
    if (k.estimated) k.sigma[8] = std::nan("");
    b.intrinsics.push_back(k);
  }
  b.source = "avs identify --dataset \"a: b\"\nnext line\t(tab) é";
  return b;
}

void ExpectNear(double a, double b, double rel) {
  if (std::isnan(a) || std::isnan(b)) {
    EXPECT_TRUE(std::isnan(a) && std::isnan(b)) << a << " vs " << b;
    return;
  }
  EXPECT_NEAR(a, b, rel * std::max(1.0, std::abs(b)));
}

TEST(AsBuiltBlock, TargetAndIntrinsicsRoundTripWithStrangeNames) {
  const std::string text = StrangeTriclopsText();
  const HeadFile hf = ParseHeadFile(YamlNode::LoadString(text, "strange.yaml"));
  ASSERT_EQ(hf.head.cameras()[0].name, kCameraName);
  ASSERT_GE(hf.head.FindLink(kLinkName), 0);
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const AsBuiltBlock b = RandomBlock(hf.head, seed);
    const std::string written = FormatAsBuiltHeadFile(text, hf.head, hf.units, b);
    const HeadFile back = ParseHeadFile(YamlNode::LoadString(written, "written.yaml"));
    ASSERT_TRUE(back.as_built);
    const AsBuiltBlock& r = *back.as_built;
    EXPECT_EQ(r.source, b.source);
    EXPECT_EQ(back.head.cameras()[0].name, kCameraName);
    ASSERT_TRUE(r.target);
    // The file is in inches and degrees: values go through one conversion each way.
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        ExpectNear(r.target->base_from_target.linear()(i, j), b.target->base_from_target.linear()(i, j), 1e-12);
    for (int i = 0; i < 3; ++i)
      ExpectNear(r.target->base_from_target.translation()[i], b.target->base_from_target.translation()[i], 1e-12);
    for (int i = 0; i < 6; ++i) ExpectNear(r.target->sigma[i], b.target->sigma[i], 1e-12);
    ASSERT_EQ(r.intrinsics.size(), b.intrinsics.size());
    for (size_t c = 0; c < b.intrinsics.size(); ++c) {
      EXPECT_EQ(r.intrinsics[c].estimated, b.intrinsics[c].estimated);
      EXPECT_EQ(r.intrinsics[c].width, b.intrinsics[c].width);
      EXPECT_EQ(r.intrinsics[c].height, b.intrinsics[c].height);
      for (int i = 0; i < kAsBuiltIntrinsicsSize; ++i) {
        EXPECT_EQ(r.intrinsics[c].values[i], b.intrinsics[c].values[i]);  // px: no unit conversion
        ExpectNear(r.intrinsics[c].sigma[i], b.intrinsics[c].sigma[i], 0);
      }
    }
    for (int k = 0; k < hf.head.num_errors(); ++k) {
      ExpectNear(r.link_errors[k], b.link_errors[k], 1e-12);
      EXPECT_EQ(r.determined[k], b.determined[k]);
    }
    // Written twice, the same text (the old block is replaced, not appended to).
    EXPECT_EQ(FormatAsBuiltHeadFile(written, hf.head, hf.units, b), written);
  }
}

TEST(AsBuiltBlock, OlderFilesWithoutTargetOrIntrinsicsStillRead) {
  const std::string text = ReadText("datasets/heads/triclops.yaml");
  const HeadFile hf = ParseHeadFile(YamlNode::LoadString(text, "t.yaml"));
  AsBuiltBlock b = RandomBlock(hf.head, 7);
  b.target.reset();
  b.intrinsics.clear();
  const std::string written = FormatAsBuiltHeadFile(text, hf.head, hf.units, b);
  EXPECT_EQ(written.find("intrinsics:"), std::string::npos);
  const HeadFile back = ParseHeadFile(YamlNode::LoadString(written, "w.yaml"));
  ASSERT_TRUE(back.as_built);
  EXPECT_FALSE(back.as_built->target);
  EXPECT_TRUE(back.as_built->intrinsics.empty());
}

// Rewriting a file whose as_built block has a flow map continued at column 0, with a comment and
// a key after the block (a fuzz finding, issue 16: the line-based cut took the continuation for
// the next top-level key, kept the rest of the old block and wrote invalid YAML).
TEST(AsBuiltBlock, RewritingCutsTheOldBlockWhereTheParserSaysItEnds) {
  const std::string head = ReadText("datasets/heads/triclops.yaml");
  const HeadFile nominal = ParseHeadFile(YamlNode::LoadString(head, "t.yaml"));
  const AsBuiltBlock b = RandomBlock(nominal.head, 11);
  std::string old = FormatAsBuiltHeadFile(head, nominal.head, nominal.units, RandomBlock(nominal.head, 12));
  const size_t block = old.rfind("\nas_built:") + 1;
  const size_t at = old.find("sigma: ", block);
  ASSERT_NE(at, std::string::npos);
  old.insert(at, "\n\n");  // `dtheta: {value: v, ` then, two lines on, `sigma: s, ...}` at column 0
  const std::string text = old;
  ASSERT_NO_THROW(ParseHeadFile(YamlNode::LoadString(text, "old.yaml")));
  const std::string written = FormatAsBuiltHeadFile(text, nominal.head, nominal.units, b);
  const HeadFile back = ParseHeadFile(YamlNode::LoadString(written, "w.yaml"));
  ASSERT_TRUE(back.as_built);
  // (Written in the file's units, deg and in: equal to rounding.)
  for (int k = 0; k < nominal.head.num_errors(); ++k)
    EXPECT_NEAR(back.as_built->link_errors[k], b.link_errors[k], 1e-15 + 1e-13 * std::abs(b.link_errors[k])) << k;
  // A key after the block (with a comment before it) survives the rewrite; the block moves to the end.
  const size_t study = head.find("\nstudy:") + 1;
  ASSERT_NE(study, std::string::npos);
  const std::string reordered =
      head.substr(0, study) + text.substr(block) + "# the study\n" + head.substr(study);
  const std::string rewritten = FormatAsBuiltHeadFile(reordered, nominal.head, nominal.units, b);
  const HeadFile again = ParseHeadFile(YamlNode::LoadString(rewritten, "r.yaml"));
  ASSERT_TRUE(again.as_built);
  EXPECT_TRUE(again.study.has_value());
  for (int k = 0; k < nominal.head.num_errors(); ++k)
    EXPECT_NEAR(again.as_built->link_errors[k], b.link_errors[k], 1e-15 + 1e-13 * std::abs(b.link_errors[k])) << k;
}

// Each mistake: the message names the file, the line and the field.
TEST(AsBuiltBlock, MistakesNameFileLineAndField) {
  const std::string text = ReadText("datasets/heads/triclops.yaml");
  const HeadFile hf = ParseHeadFile(YamlNode::LoadString(text, "t.yaml"));
  const std::string good = FormatAsBuiltHeadFile(text, hf.head, hf.units, RandomBlock(hf.head, 3));
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases = {
      {"      estimated: false\n", "      estimated: false\n      fx_typo: 1\n", "fx_typo"},
      {"      estimated: true\n", "      estimated: maybe\n", "estimated"},
      {"    \"right\":\n      estimated: false\n", "    \"middle\":\n      estimated: false\n", "unknown camera 'middle'"},
      {"      height: 480\n", "      height: -480\n", "height"},
      {"    sigma: {tx: ", "    sigma: {tq: 1, tx: ", "tq"},
  };
  for (const Case& c : cases) {
    std::string bad = good;
    const size_t p = bad.find(c.from);
    ASSERT_NE(p, std::string::npos) << c.from;
    bad.replace(p, c.from.size(), c.to);
    try {
      ParseHeadFile(YamlNode::LoadString(bad, "bad.yaml"));
      ADD_FAILURE() << "accepted: " << c.to;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_GT(e.line(), 1) << e.what();
    }
  }
  // A held camera with a σ.
  std::string bad = good;
  const size_t held = bad.find("      estimated: false\n");
  ASSERT_NE(held, std::string::npos);
  const size_t fx = bad.find("fx: {value: ", held);
  const size_t close = bad.find("}", fx);
  bad.insert(close, ", sigma: 0.5");
  EXPECT_THROW(
      {
        try {
          ParseHeadFile(YamlNode::LoadString(bad, "bad.yaml"));
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("held parameter"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
}

// The head-file rule: an as_built block means nominal + link errors + mounts.
TEST(AsBuiltBlock, ModelForUseAppliesErrorsAndMounts) {
  const std::string text = ReadText("datasets/heads/triclops.yaml");
  const HeadFile nominal = ParseHeadFile(YamlNode::LoadString(text, "t.yaml"));
  EXPECT_FALSE(nominal.as_built);
  const Head n = nominal.ModelForUse();
  for (int l = 0; l < n.num_links(); ++l) EXPECT_EQ(n.links()[l].nominal.alpha, nominal.head.links()[l].nominal.alpha);
  const AsBuiltBlock b = RandomBlock(nominal.head, 5);
  const HeadFile ab = ParseHeadFile(YamlNode::LoadString(FormatAsBuiltHeadFile(text, nominal.head, nominal.units, b), "a.yaml"));
  const Head m = ab.ModelForUse();
  for (int l = 0; l < m.num_links(); ++l) {
    const DhParameters& p = m.links()[l].nominal;
    const DhParameters& q = nominal.head.links()[l].nominal;
    EXPECT_NEAR(p.theta - q.theta, b.link_errors[4 * l + kTheta], 1e-12);
    EXPECT_NEAR(p.d - q.d, b.link_errors[4 * l + kD], 1e-12);
    EXPECT_NEAR(p.r - q.r, b.link_errors[4 * l + kR], 1e-12);
    EXPECT_NEAR(p.alpha - q.alpha, b.link_errors[4 * l + kAlpha], 1e-12);
  }
  for (int c = 0; c < m.num_cameras(); ++c)
    EXPECT_LT((m.cameras()[c].link_from_camera.matrix() - b.mounts[c].matrix()).norm(), 1e-9);
  EXPECT_NE(ab.ModelDescription().find("as-built"), std::string::npos);
}

}  // namespace
}  // namespace avs::io

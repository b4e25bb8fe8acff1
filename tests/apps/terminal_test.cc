// The terminal side of avs (help text, --version, "did you mean", the deprecated confidence flag)
// and `avs report` (the report script on small fixtures, its messages, the summary file's mode).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "cli.h"
#include "model/io/head_file.h"
#include "model/io/head_writer.h"

namespace avs::testing {
namespace {

void Write(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

TEST(TerminalCli, HelpPrintsShortestRoundTripDefaults) {
  const CliResult r = RunAvs("check --help");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--confidence (double, default \"0.95\")"), std::string::npos) << r.output;
  // No command's help shows gflags' 17-digit rendering of a double (0.94999999999999996).
  for (const char* cmd : {"design", "optimize", "identify", "check", "detect", "target", "simulate", "report"}) {
    const CliResult h = RunAvs(std::string(cmd) + " --help");
    EXPECT_EQ(h.status, 0) << cmd;
    EXPECT_FALSE(std::regex_search(h.output, std::regex("default \"-?[0-9]*\\.[0-9]{12,}"))) << cmd << h.output;
  }
}

TEST(TerminalCli, HelpSaysWhatOutAndPlanAre) {
  const CliResult s = RunAvs("simulate --help");
  EXPECT_NE(s.output.find("simulate, the dataset folder"), std::string::npos) << s.output;
  const CliResult c = RunAvs("check --help");
  EXPECT_EQ(c.output.find("(empty: every plan)"), std::string::npos) << "empty is an error for check";
}

TEST(TerminalCli, VersionIsTheCMakeProjectVersion) {
  // Read the version from the top-level CMakeLists.txt, independently of the binary.
  const std::string cm = ReadFile(std::string(AVS_SOURCE_DIR) + "/CMakeLists.txt");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(cm, m, std::regex("project\\(avs VERSION ([0-9.]+)")));
  for (const char* arg : {"--version", "version"}) {
    const CliResult r = RunAvs(arg);
    EXPECT_EQ(r.status, 0);
    EXPECT_EQ(r.output, "avs " + m[1].str() + "\n");
  }
}

TEST(TerminalCli, DidYouMeanForCommandsAndFlags) {
  CliResult r = RunAvs("desing");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean design?"), std::string::npos) << r.output;
  r = RunAvs("help chek");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean check?"), std::string::npos) << r.output;
  r = RunAvs("design --thread=2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean --threads?"), std::string::npos) << r.output;
  r = RunAvs("design --plann=1");  // one edit from two flags: both offered
  EXPECT_NE(r.output.find("--plans or --plan"), std::string::npos) << r.output;
  r = RunAvs("design --xyzzy=1");  // nothing close: no suggestion
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output.find("did you mean"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--xyzzy is not a flag of this command"), std::string::npos) << r.output;
}

// An as-built file of TRICLOPS with every link error 0 and determined (σ = 1e-5 mm or rad): the
// check's k depends only on --confidence.
std::string ZeroAsBuilt(const std::string& dir) {
  const std::string head_path = std::string(AVS_SOURCE_DIR) + "/datasets/heads/triclops.yaml";
  const io::HeadFile hf = io::LoadHeadFile(head_path);
  io::AsBuiltBlock b;
  const int n = hf.head.num_errors();
  b.link_errors = Eigen::VectorXd::Zero(n);
  b.link_error_sigma = Eigen::VectorXd::Constant(n, 1e-5);
  b.determined.assign(n, true);
  b.source = "terminal_test";
  const std::string path = dir + "/as-built.yaml";
  Write(path, io::FormatAsBuiltHeadFile(ReadFile(head_path), hf.head, hf.units, b));
  return path;
}

TEST(TerminalCli, ConfidenceIsOneFlagAndTheOldNameStillWorks) {
  const std::string dir = TempDir("confidence");
  const std::string ab = ZeroAsBuilt(dir);
  const std::string base = "check --as_built=" + ab + " --plans=datasets/plans/triclops-table1.yaml --plan=1 ";
  // z such that P(|Z| <= z) = 0.5: the normal quantile at 0.75 (tables: 0.6744897501960817).
  const double k50 = 0.6744897501960817;
  CliResult r = RunAvs(base + "--confidence=0.5 --json=" + dir + "/new.json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NEAR(nlohmann::json::parse(ReadFile(dir + "/new.json"))["k"].get<double>(), k50, 1e-9);
  r = RunAvs(base + "--identify_confidence 0.5 --json=" + dir + "/old.json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--identify_confidence is deprecated, use --confidence"), std::string::npos) << r.output;
  EXPECT_NEAR(nlohmann::json::parse(ReadFile(dir + "/old.json"))["k"].get<double>(), k50, 1e-9);
  // identify takes the same flag (and the old name).
  for (const char* f : {"--confidence=0.9", "--identify_confidence=0.9"}) {
    r = RunAvs(std::string("identify ") + f);
    EXPECT_EQ(r.output.find("is not a flag"), std::string::npos) << r.output;
  }
}

// --- avs report -----------------------------------------------------------------------------

// A design study over pan x pitch x roll (axis names starting with "p" were once dropped), one
// plan, paper-mode error (1 + pan + 2 pitch + 10 [roll = 1]) % and worst-mode twice that. The roll
// axis is not drawn: each map cell must show its maximum over roll (roll = 1), not the last value.
struct ReportFixture {
  std::string dir, json, csv;
};

ReportFixture MakeReportFixture(const std::string& name, const std::string& schema = "\"schema_version\": 2,") {
  ReportFixture f{TempDir(name), "", ""};
  f.json = f.dir + "/design.json";
  f.csv = f.dir + "/design.csv";
  std::string csv =
      "plan,configuration,image_point,pan_deg,pitch_deg,roll_deg,status,px_mm,py_mm,pz_mm,range_mm,fixed_ex_mm,"
      "fixed_ey_mm,fixed_ez_mm,fixed_abs_mm,fixed_rel,worst_abs_mm,rss_abs_mm,mc_mean_mm,mc_percentile_mm,mc_max_mm,"
      "covariance_rms_mm\n";
  int c = 0;
  for (int pan = 0; pan < 2; ++pan)
    for (int pitch = 0; pitch < 2; ++pitch)
      for (int roll = 0; roll < 3; ++roll) {
        const double pct = 1 + pan + 2 * pitch + (roll == 1 ? 10 : 0);
        const double range = 1000;  // mm
        csv += "\"1\"," + std::to_string(c++) + ",0," + std::to_string(pan) + "," + std::to_string(pitch) + "," +
               std::to_string(roll) + ",ok,0,0,1000," + std::to_string(range) + ",0,0,0," +
               std::to_string(pct * 10) + "," + std::to_string(pct / 100) + "," + std::to_string(2 * pct * 10) +
               ",,,,,\n";
      }
  Write(f.csv, csv);
  Write(f.json, "{" + schema + R"(
  "head": "fixture", "model": "first-order", "mode": "paper", "unknown_field_is_ignored": [1, 2],
  "study": {"kind": "grid", "configurations": 12, "image_point_unit": "in"},
  "left_out": {"evaluated": 12, "behind_camera": 0, "degenerate": 0},
  "plans": [{"name": "1", "max_relative_error_percent": 14, "relative_cost": 3.5, "description": "fixture",
             "modes": {"paper": {"max_relative_error_percent": 14}, "worst": {"max_relative_error_percent": 28},
                       "rss": null, "monte_carlo": null},
             "sensitivity": {"max_relative_error_percent": 14,
                             "ranking": [{"feature": "dtheta[pan]", "share_percent": 10, "alone_percent": 12,
                                          "tolerance": 0.8, "tolerance_unit": "deg"}]}}]
})");
  return f;
}

const std::string kScript = std::string(AVS_SOURCE_DIR) + "/apps/report/avs_report.py";

TEST(Report, MapsKeepAxesStartingWithPAndShowTheMaximumOfAHiddenAxis) {
  const ReportFixture f = MakeReportFixture("report-maps");
  const std::string py =
      "import json, sys; sys.path.insert(0, '" + std::string(AVS_SOURCE_DIR) + "/apps/report'); "
      "import avs_report as r; r.import_plotting(); rows = r.read_csv('" + f.csv + "'); "
      "axes = r.study_axes(rows); xs, ys, z = r.error_map(rows, '1', r.paper_rel, axes); "
      "print(json.dumps({'axes': axes, 'xs': list(xs), 'ys': list(ys), 'z': z.tolist()}))";
  const CliResult r = RunCommand("/usr/bin/python3 -c \"" + py + "\"");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["axes"], nlohmann::json({"pan_deg", "pitch_deg", "roll_deg"}));
  // Rows: the first axis (pan), columns: the second (pitch); the maximum over roll is at roll = 1.
  for (int pan = 0; pan < 2; ++pan)
    for (int pitch = 0; pitch < 2; ++pitch)
      EXPECT_NEAR(j["z"][pan][pitch].get<double>(), 11 + pan + 2 * pitch, 1e-9) << pan << " " << pitch;

  // The whole report: the maps are drawn (not reported missing) and say what the cells hold.
  const CliResult rep = RunAvs("report --design=" + f.json + " --design_csv=" + f.csv + " --out=" + f.dir + "/r.html");
  ASSERT_EQ(rep.status, 0) << rep.output;
  const std::string html = ReadFile(f.dir + "/r.html");
  EXPECT_NE(html.find("<figure data-plot=\"error-maps\">"), std::string::npos);
  EXPECT_NE(html.find("maximum over roll (deg)"), std::string::npos);
  EXPECT_EQ(rep.output.find("warning"), std::string::npos) << rep.output;
}

TEST(Report, SchemaVersionIsChecked) {
  const ReportFixture future = MakeReportFixture("report-v3", "\"schema_version\": 3,");
  CliResult r = RunAvs("report --design=" + future.json + " --out=" + future.dir + "/r.html");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find(future.json + ": schema_version 3 is not supported"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;

  const ReportFixture old = MakeReportFixture("report-v1", "");
  r = RunAvs("report --design=" + old.json + " --design_csv=" + old.csv + " --out=" + old.dir + "/r.html");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning: " + old.json + " has no schema_version; read as version 1"), std::string::npos)
      << r.output;
}

TEST(Report, AMissingFieldIsNamedWithItsFile) {
  const std::string dir = TempDir("report-field");
  Write(dir + "/design.json", R"({"schema_version": 2, "study": {}, "left_out": {}})");
  const CliResult r = RunAvs("report --design=" + dir + "/design.json --out=" + dir + "/r.html");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find(dir + "/design.json: missing field 'plans'"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
}

// identify.json's per-corner residuals and coverage map (issue 12): a histogram over corners and
// one coverage panel per camera, with the empty cells named; a malformed map is a named error.
TEST(Report, IdentifyResidualsAndCoverageAreDrawn) {
  const std::string dir = TempDir("report-coverage");
  const std::string head = R"({"schema_version": 2, "frames": 2, "corners": 4, "rms_before_px": 3.0,
  "rms_after_px": 0.2, "parameters": [],
  "rms_per_frame": [{"frame": "f0", "before": 3.0, "after": 0.2}, {"frame": "f1", "before": 3.1, "after": 0.25}],
  "rms_per_camera": [{"camera": "left", "before": 3.0, "after": 0.2}],
  "corner_residuals": {"columns": ["frame", "camera", "tag", "corner", "u_px", "v_px", "du_px", "dv_px"],
    "rows": [["f0", "left", 1, 0, 10, 10, 0.3, 0.4], ["f0", "left", 1, 1, 100, 10, 0.1, 0.0],
             ["f1", "left", 1, 2, 100, 100, 0.0, 0.2], ["f1", "left", 1, 3, 10, 100, 0.6, 0.8]]},
  "coverage": [{"camera": "left", "cols": 2, "rows": 1, "image_size": [640, 480], )";
  Write(dir + "/id.json", head + R"("counts": [4, 0], "cells_covered": 1}]})");
  CliResult r = RunAvs("report --identify=" + dir + "/id.json --out=" + dir + "/r.html");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string html = ReadFile(dir + "/r.html");
  EXPECT_NE(html.find("<figure data-plot=\"coverage\">"), std::string::npos);
  EXPECT_NE(html.find("Empty cells: left: 1 empty"), std::string::npos);
  // Median of |r| over the four corners (0.5, 0.1, 0.2, 1.0) is 0.35 px.
  EXPECT_NE(html.find("4 corners: median 0.350 px"), std::string::npos);

  Write(dir + "/bad.json", head + R"("counts": [4], "cells_covered": 1}]})");
  r = RunAvs("report --identify=" + dir + "/bad.json --out=" + dir + "/bad.html");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find(dir + "/bad.json: coverage of camera 'left'"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
}

TEST(Report, APythonWithoutMatplotlibGetsAMessageNotATraceback) {
  // A module path whose matplotlib cannot be imported, as on a machine without python3-matplotlib.
  const ReportFixture f = MakeReportFixture("report-nompl");
  std::system(("mkdir -p " + f.dir + "/fake/matplotlib").c_str());
  Write(f.dir + "/fake/matplotlib/__init__.py", "raise ImportError('No module named matplotlib')\n");
  const CliResult r = RunCommand("PYTHONPATH=" + f.dir + "/fake " + AVS_BINARY + " report --design=" + f.json +
                                 " --design_csv=" + f.csv + " --out=" + f.dir + "/r.html");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("cannot import matplotlib"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("python3-matplotlib"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
  EXPECT_TRUE(ReadFile(f.dir + "/r.html").empty());
}

TEST(Report, SummaryIsWrittenWithMode0644AndNamesTheModes) {
  const ReportFixture f = MakeReportFixture("report-summary");
  const CliResult r = RunCommand("umask 077 && " + std::string(AVS_BINARY) + " report --from=" + f.dir +
                                 " --summary=" + f.dir + "/summary.json");
  ASSERT_EQ(r.status, 0) << r.output;
  struct stat st {};
  ASSERT_EQ(stat((f.dir + "/summary.json").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  EXPECT_NE(r.output.find("max |E|/|P| 14.00 % paper mode"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("28.00 % worst mode"), std::string::npos) << r.output;
  const nlohmann::json s = nlohmann::json::parse(ReadFile(f.dir + "/summary.json"));
  EXPECT_EQ(s["plan1"]["worst_max_relative_error_percent"].get<double>(), 28);
}

TEST(Report, TheSummarySaysWhyACheckIsInconclusive) {
  const std::string dir = TempDir("report-check");
  // Two link errors of one part: one not measurable (sigma null), one measured but too uncertain.
  const std::string lines =
      R"("lines": [{"part": "pan", "parameter": "dtheta[1]", "value": 0, "sigma": null, "tolerance": 0.01,
                    "verdict": "UNDETERMINED"},
                   {"part": "pan", "parameter": "dr[1]", "value": 0.1, "sigma": 0.1, "tolerance": 0.127,
                    "verdict": "UNDETERMINED"}], "parts": {"pan": "UNDETERMINED"}, "any_fail": false, "k": 1.96,
       "confidence": 0.95)";
  Write(dir + "/check.json", "{\"schema_version\": 2, " + lines + "}");
  CliResult r = RunAvs("report --from=" + dir + " --summary=" + dir + "/s.json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("INCONCLUSIVE, every part UNDETERMINED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 not measurable from these images"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 measured, but"), std::string::npos) << r.output;
  // A check whose noise model is not trusted gives no verdict, and says that instead.
  Write(dir + "/check.json", "{\"schema_version\": 2, \"trusted\": false, " + lines + "}");
  r = RunAvs("report --from=" + dir + " --summary=" + dir + "/s.json");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("NO VERDICT: the identification's noise model cannot be trusted"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("1 measured, but"), std::string::npos) << r.output;
}

TEST(Report, NoInputIsBadInput) {
  const std::string dir = TempDir("report-none");
  const CliResult r = RunAvs("report --out=" + dir + "/r.html");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("no input"), std::string::npos) << r.output;
}

TEST(PlanFile, AngularCostFactorDefaultsToThePapers) {
  // A plan file whose cost block gives only the reference length prices angles exactly as one
  // that spells out the paper's factor 1.5 (Section 6.2, footnote 3), and differently from 1.
  const std::string dir = TempDir("plan-default");
  const std::string plans = ReadFile("datasets/plans/triclops-table1.yaml");
  auto cost_of = [&](const std::string& cost_line) {
    std::string text = plans;
    const size_t at = text.find("\ncost:");
    if (at == std::string::npos)
      text = "cost: " + cost_line + "\n" + text;
    else
      text.replace(at + 1, text.find('\n', at + 1) - at - 1, "cost: " + cost_line);
    Write(dir + "/p.yaml", text);
    const CliResult r = RunAvs("design --head datasets/heads/triclops.yaml --plans " + dir +
                               "/p.yaml --plan 1 --steps tilt=20,vergence=20 --mc_samples 0 --json " + dir + "/d.json");
    EXPECT_EQ(r.status, 0) << r.output;
    return nlohmann::json::parse(ReadFile(dir + "/d.json"))["plans"][0]["relative_cost"].get<double>();
  };
  const double defaulted = cost_of("{angle_reference_length_mm: 1}");
  EXPECT_DOUBLE_EQ(defaulted, cost_of("{angle_reference_length_mm: 1, angular_cost_factor: 1.5}"));
  EXPECT_NE(defaulted, cost_of("{angle_reference_length_mm: 1, angular_cost_factor: 1}"));
}

}  // namespace
}  // namespace avs::testing

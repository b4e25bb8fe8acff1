// The README's main job (apps/run-main) on the shipped data, as a user runs it: every step runs,
// the report holds every section with a real plot, and the printed summary (out/summary.json)
// agrees with the commands' JSON outputs. Hermetic: it runs the avs binary under test
// (AVS_BIN=..., so no package install and no build of the source tree's build/), and nothing is
// written outside its temporary folder. A minute or more (the optimisation dominates): label slow.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "cli.h"

namespace avs::testing {
namespace {

struct MainJob {
  int status = -1;
  std::string output, dir;
};

MainJob RunMainJob() {
  MainJob j;
  j.dir = TempDir("main-job");
  const CliResult r = RunCommand(std::string("cd ") + AVS_SOURCE_DIR + " && AVS_BIN=" + AVS_BINARY +
                                 " apps/run-main " + j.dir + "/out");
  j.status = r.status;
  j.output = r.output;
  return j;
}

nlohmann::json Json(const std::string& path) { return nlohmann::json::parse(ReadFile(path)); }

void RunsAndWritesEveryOutput(const MainJob& j) {
  for (const char* f : {"design.json", "design.csv", "optimize.json", "optimal-plan.yaml", "identify.json",
                        "as-built.yaml", "check.json", "as-built-design.json", "as-built-design.csv", "report.html",
                        "summary.json"})
    EXPECT_FALSE(ReadFile(j.dir + "/out/" + f).empty()) << f;
  EXPECT_NE(j.output.find("== summary =="), std::string::npos);
}

void AsBuiltCsvHoldsTheUncompensatedAndCompensatedSweeps(const MainJob& j) {
  const std::string csv = ReadFile(j.dir + "/out/as-built-design.csv");
  const size_t configurations = Json(j.dir + "/out/as-built-design.json")["study"]["configurations"].get<size_t>();
  std::map<std::string, size_t> rows;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("plan,configuration,image_point,tilt_deg,vergence_deg,status", 0), 0u);
  while (std::getline(in, line)) ++rows[line.substr(0, line.find("\","))];
  EXPECT_EQ(rows["\"1"], configurations);
  EXPECT_EQ(rows["\"as-built (uncompensated)"], configurations);
  EXPECT_EQ(rows["\"compensated (1 sigma)"], configurations);
  EXPECT_EQ(rows.size(), 3u);
}

void ReportHoldsEverySectionWithItsPlots(const MainJob& j) {
  const std::string html = ReadFile(j.dir + "/out/report.html");
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.find("http://"), std::string::npos) << "the report must be self-contained";
  EXPECT_EQ(html.find("https://"), std::string::npos) << "the report must be self-contained";
  // Section id -> the plots it must hold.
  const std::vector<std::pair<std::string, std::vector<std::string>>> sections = {
      {"design", {"error-maps"}},
      {"sensitivity", {"sensitivity"}},
      {"cost", {"cost-accuracy"}},
      {"identification", {"link-errors"}},
      {"residuals", {"residuals-per-frame", "residuals-histogram"}},
      {"as-built", {"as-built-maps"}}};
  std::vector<size_t> at;
  for (const auto& [id, plots] : sections) {
    const size_t pos = html.find("id=\"" + id + "\"");
    ASSERT_NE(pos, std::string::npos) << "no section " << id;
    at.push_back(pos);
  }
  for (size_t s = 0; s < sections.size(); ++s) {
    const size_t end = s + 1 < at.size() ? at[s + 1] : html.size();
    ASSERT_LT(at[s], end) << "sections out of order at " << sections[s].first;
    const std::string body = html.substr(at[s], end - at[s]);
    EXPECT_EQ(body.find("class=\"missing\""), std::string::npos) << sections[s].first << " says an input is missing";
    for (const std::string& plot : sections[s].second) {
      // (std::regex would overflow the stack on a payload this long.)
      const size_t fig = body.find("<figure data-plot=\"" + plot + "\">");
      ASSERT_NE(fig, std::string::npos) << "no plot " << plot << " in section " << sections[s].first;
      const std::string prefix = "src=\"data:image/png;base64,";
      const size_t img = body.find(prefix, fig), close = body.find("</figure>", fig);
      ASSERT_LT(img, close) << plot << ": no inline PNG";
      const size_t b = img + prefix.size(), e = body.find('"', b);
      ASSERT_NE(e, std::string::npos);
      const std::string payload = body.substr(b, e - b);
      EXPECT_GT(payload.size(), 2048u) << plot << ": the image is (nearly) empty";
      EXPECT_EQ(payload.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/="),
                std::string::npos)
          << plot << ": not base64";
      EXPECT_EQ(payload.rfind("iVBORw0KGgo", 0), 0u) << plot << ": not a PNG";
    }
  }
}

void SummaryMatchesTheJsonOutputs(const MainJob& j) {
  const std::string out = j.dir + "/out/";
  const nlohmann::json s = Json(out + "summary.json");
  const nlohmann::json design = Json(out + "design.json"), opt = Json(out + "optimize.json"),
                       ident = Json(out + "identify.json"), check = Json(out + "check.json"),
                       ab = Json(out + "as-built-design.json");

  nlohmann::json plan1;
  for (const auto& p : design["plans"])
    if (p["name"] == "1") plan1 = p;
  ASSERT_FALSE(plan1.is_null());
  EXPECT_DOUBLE_EQ(s["plan1"]["max_relative_error_percent"].get<double>(),
                   plan1["max_relative_error_percent"].get<double>());
  EXPECT_DOUBLE_EQ(s["plan1"]["relative_cost"].get<double>(), plan1["relative_cost"].get<double>());
  // The worst-sign bound the as-built head is compared with (it vanished from the summary once,
  // when avs design stopped computing worst signs in paper mode: run-main gives --worst_signs).
  ASSERT_TRUE(s["plan1"]["worst_max_relative_error_percent"].is_number());
  EXPECT_DOUBLE_EQ(s["plan1"]["worst_max_relative_error_percent"].get<double>(),
                   plan1["modes"]["worst"]["max_relative_error_percent"].get<double>());
  EXPECT_NE(j.output.find("plan 1's worst-mode bound"), std::string::npos);

  EXPECT_DOUBLE_EQ(s["optimal"]["cost"].get<double>(), opt["optimal"]["cost"].get<double>());
  EXPECT_DOUBLE_EQ(s["optimal"]["max_relative_error_percent"].get<double>(),
                   opt["optimal"]["error"]["verification_grid_exact_percent"].get<double>());
  // The optimised plan is no dearer than plan 1, which it must match in accuracy.
  EXPECT_LE(s["optimal"]["cost"].get<double>(), s["plan1"]["relative_cost"].get<double>());

  EXPECT_DOUBLE_EQ(s["identify"]["rms_before_px"].get<double>(), ident["rms_before_px"].get<double>());
  EXPECT_DOUBLE_EQ(s["identify"]["rms_after_px"].get<double>(), ident["rms_after_px"].get<double>());
  // TRICLOPS has 5 links, so 20 link errors (mounts and the target pose are not link errors: the
  // summary once counted them, "10 of 38"); which are measured, from avs check's lines.
  const int links = 20;
  ASSERT_EQ(check["lines"].size(), 20u);
  int identified = 0;
  for (const auto& l : check["lines"]) identified += l["determined"].get<bool>() ? 1 : 0;
  EXPECT_EQ(s["identify"]["link_errors"].get<int>(), links);
  EXPECT_EQ(s["identify"]["link_errors_identified"].get<int>(), identified);
  EXPECT_EQ(s["identify"]["link_errors_undetermined"].get<int>(), links - identified);

  std::map<std::string, int> lines, parts;
  for (const auto& l : check["lines"]) ++lines[l["verdict"].get<std::string>()];
  for (const auto& [name, v] : check["parts"].items()) ++parts[v.get<std::string>()];
  for (const char* v : {"PASS", "FAIL", "UNDETERMINED"}) {
    EXPECT_EQ(s["check"]["parameters"][v].get<int>(), lines[v]) << v;
    EXPECT_EQ(s["check"]["parts"][v].get<int>(), parts[v]) << v;
  }
  EXPECT_EQ(s["check"]["parameters"]["PASS"].get<int>() + s["check"]["parameters"]["FAIL"].get<int>() +
                s["check"]["parameters"]["UNDETERMINED"].get<int>(),
            static_cast<int>(check["lines"].size()));
  EXPECT_EQ(s["check"]["any_fail"].get<bool>(), check["any_fail"].get<bool>());
  EXPECT_EQ(s["check"]["exit_status"].get<int>(), check["any_fail"].get<bool>() ? 1 : 0);

  EXPECT_DOUBLE_EQ(s["as_built"]["uncompensated_max_relative_error_percent"].get<double>(),
                   ab["as_built"]["uncompensated"]["max_relative_error_percent"].get<double>());
  EXPECT_DOUBLE_EQ(s["as_built"]["compensated_max_relative_error_percent"].get<double>(),
                   ab["as_built"]["compensated_rms"]["max_relative_error_percent"].get<double>());

  // What was printed is what was written.
  ASSERT_GE(s["lines"].size(), 6u);
  for (const auto& l : s["lines"]) EXPECT_NE(j.output.find(l.get<std::string>()), std::string::npos) << l;
}

void WritesNothingIntoTheSourceTree(const MainJob& j) {
  // The detections cache is a real file in the output folder, beside the symlinked manifest.
  const std::filesystem::path cache = j.dir + "/out/triclops-sim/detections.yaml";
  EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::symlink_status(cache))) << cache;
  EXPECT_EQ(j.output.find("Building CXX"), std::string::npos) << "run-main built avs";
  // Every message is avs's own: no Python warning (numpy's "RuntimeWarning: All-NaN slice" once
  // came from the report's contour levels of a map of zeros) and no traceback.
  EXPECT_EQ(j.output.find("Warning:"), std::string::npos) << j.output;
  EXPECT_EQ(j.output.find("Traceback"), std::string::npos) << j.output;
}

// One test, one run of the main job (several minutes of work shared by the checks below).
TEST(MainJobSlow, RunsOnTheShippedData) {
  const auto dataset = std::filesystem::path(AVS_SOURCE_DIR) / "datasets/triclops-sim";
  const auto before = std::filesystem::exists(dataset / "detections.yaml")
                          ? std::filesystem::last_write_time(dataset / "detections.yaml")
                          : std::filesystem::file_time_type::min();
  const MainJob j = RunMainJob();
  ASSERT_EQ(j.status, 0) << j.output;
  {
    SCOPED_TRACE("WritesNothingIntoTheSourceTree");
    WritesNothingIntoTheSourceTree(j);
    const auto after = std::filesystem::exists(dataset / "detections.yaml")
                           ? std::filesystem::last_write_time(dataset / "detections.yaml")
                           : std::filesystem::file_time_type::min();
    EXPECT_TRUE(before == after) << "datasets/triclops-sim/detections.yaml was written";
  }
  {
    SCOPED_TRACE("RunsAndWritesEveryOutput");
    RunsAndWritesEveryOutput(j);
  }
  {
    SCOPED_TRACE("AsBuiltCsvHoldsTheUncompensatedAndCompensatedSweeps");
    AsBuiltCsvHoldsTheUncompensatedAndCompensatedSweeps(j);
  }
  {
    SCOPED_TRACE("ReportHoldsEverySectionWithItsPlots");
    ReportHoldsEverySectionWithItsPlots(j);
  }
  {
    SCOPED_TRACE("SummaryMatchesTheJsonOutputs");
    SummaryMatchesTheJsonOutputs(j);
  }
}

}  // namespace
}  // namespace avs::testing

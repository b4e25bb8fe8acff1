#pragma once
// Shared by the design-study commands (design, optimize, main): the study from the head file
// with flag overrides, option parsing with clear errors, and text formatting of results (JSON:
// apps/study_json.h, so that this header does not carry nlohmann).
#include <string>

#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/sensitivity.h"
#include "model/sweep.h"
#include "model/tolerance_plan.h"

namespace avs::app {

// Head file's study with --steps, --path_steps and --image_point applied. Throws
// std::runtime_error with the flag's name when a flag is malformed.
SweepDomain StudyFromFlags(const io::HeadFile& head_file);

ErrorModel ParseErrorModel(const std::string& s);   // --model
StudyMode ParseStudyMode(const std::string& s);  // --mode
MonteCarloOptions MonteCarloFromFlags();

// The per-record value of the headline mode (|E| of the fixed errors, worst, MC percentile or RSS).
double (*HeadlineValue(StudyMode m))(const ConfigurationRecord&);

// The version of every JSON the report reads (design.json, optimize.json). 2: task-space study
// points, the metric, coverage by reason, worst case against depth.
inline constexpr int kStudySchemaVersion = 2;

// The summary of the chosen headline mode (statistical: Monte Carlo, or RSS without samples).
const ModeSummary& Headline(const SweepResult& r, StudyMode m);

// Display helpers: axis values in the head file's units ("tilt -9.8 deg, vergence 44 deg").
std::string DescribeConfiguration(const io::HeadFile& hf, const SweepDomain& d, size_t configuration);
std::string FeatureLabel(const TolerancePlan& plan, int part, int parameter);  // "dalpha[vergence]"
double ToFileUnits(const io::FileUnits& u, int parameter, double value);       // rad/mm → file units
const std::string& FileUnitName(const io::FileUnits& u, int parameter);

// A value in the study's metric (MetricMax): "1.23 %" (relative), "0.0123 in" (absolute, the
// head file's length unit), "1.23 % of 600 mm" (working distance; in the head's unit).
std::string FormatMetric(const io::HeadFile& hf, const SweepDomain& d, double value);
// What the metric's numbers are: "|E|/|P^N|", "|E| (in)", "|E|/D, D = 600 mm".
std::string MetricDescription(const io::HeadFile& hf, const SweepDomain& d);
// The coverage check (model/sweep.h CheckCoverage): throws std::runtime_error when nothing was
// evaluated, prints a loud warning to stderr (and returns it) when a large share was left out.
std::string EnforceCoverage(const io::HeadFile& hf, const SweepDomain& d, const Coverage& coverage,
                            const std::string& what);

// Per-configuration CSV of a sweep (one row per configuration and image point; the header first
// when `header`), handed to `append` about 64 KB at a time: `avs design --csv` streams it into
// its output (io::OutputSet::StageStreamed) instead of holding ~200 bytes a row in memory.
void WriteSweepCsv(const io::HeadFile& hf, const SweepDomain& d, const SweepResult& r, const std::string& plan_name,
                   bool header, const io::TextSink& append);

}  // namespace avs::app

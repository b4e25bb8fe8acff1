#include "apps/flags.h"

DEFINE_string(head, "", "head file (YAML), e.g. datasets/heads/triclops.yaml");
DEFINE_string(plans, "", "tolerance-plan file (YAML), e.g. datasets/plans/triclops-table1.yaml");
DEFINE_string(plan, "", "name of one plan in --plans (empty: every plan)");
DEFINE_string(out, "", "output file");
DEFINE_string(json, "", "write the results as JSON to this file");
DEFINE_string(csv, "", "write per-configuration results as CSV to this file");
DEFINE_int32(threads, 0, "worker threads (0: all cores); results do not depend on it");
DEFINE_uint64(seed, 1, "random seed (results are reproducible for a given seed)");
DEFINE_string(dataset, "", "capture dataset folder (holding manifest.yaml) or manifest file");
DEFINE_string(target, "", "AprilTag target file (YAML)");
DEFINE_string(progress, "auto", "progress bar: auto (on a terminal), always, never");
DEFINE_string(as_built, "", "as-built head file written by `avs identify`");

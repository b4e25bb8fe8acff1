#pragma once
// Where `avs identify` gets its data: a capture dataset (calib/dataset.h; its tags detected, or
// read from detections.yaml where the images have not changed), or an observations file (YAML)
// holding the head file's path, per-camera intrinsics, frames with joint values, and corner
// observations with their target points (for tools and tests).
//
// Format (docs/identification.md):
//   head: ../heads/triclops.yaml            # relative to this file
//   units: {length: mm, angle: deg}         # of joints and target points
//   cameras:
//     left: {width: 640, height: 480, fx: 800, fy: 800, cx: 319.5, cy: 239.5,
//            k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}      # px, OpenCV's model
//   frames:
//     - {id: f0, joints: {pan: 1.5, tilt: -3, verge_left: 2, verge_right: -2}}
//   observations:   # frame index, camera, tag id, corner, target point X Y Z, pixel u v
//     - [0, left, 12, 0, 70.0, 140.0, 0, 311.25, 207.5]
#include <memory>
#include <string>
#include <vector>

#include "calib/dataset.h"
#include "calib/detection.h"
#include "calib/observation.h"
#include "model/io/head_file.h"

namespace avs {

struct IdentificationInput {
  io::HeadFile head_file;       // the nominal head (data.head points here)
  std::string head_text;        // its text, to write the as-built file from
  CaptureData data;
  std::vector<std::string> inputs;  // every file read (outputs must not overwrite them)
  // From a capture dataset: the detection summary, and the ground truth of a synthetic one
  // (its true corners as LoadCaptureForIdentification was asked: truth->corners_read).
  std::optional<calib::DetectionSummary> detection;
  std::optional<calib::GroundTruth> truth;
};

// `path` is either a capture dataset (a folder holding manifest.yaml, or the manifest: its tags
// are detected, from the cache where the images have not changed, and every kept tag's four
// corners become observations of the target points they show) or an observations file (the
// format above). Throws io::InputError (file, line, field) for mistakes in the files.
// true_corners: whether a synthetic dataset's true corners are read (calib::LoadDataset); the
// identify and evaluate commands skip them (they compare link errors and mounts), tests that
// check detections against them read them.
std::unique_ptr<IdentificationInput> LoadCaptureForIdentification(
    const std::string& path, const calib::DetectOptions& detect = calib::DetectOptions{},
    calib::TrueCornerLoad true_corners = calib::TrueCornerLoad::kRead);

// Observations from a dataset and its detections (every camera must have intrinsics).
std::unique_ptr<IdentificationInput> ObservationsFromDetections(const calib::Dataset& dataset,
                                                                const calib::DatasetDetections& detections);

// The capture restricted to `frames` (indices into data, in the order given; each at most once):
// frames renumbered 0.., their ids and observations kept. For held-out splits and folds.
CaptureData SelectFrames(const CaptureData& data, const std::vector<int>& frames);

// Writes `data` in the format above (for tests and tools); head_path as it should be written.
std::string FormatObservationsFile(const CaptureData& data, const std::string& head_path);

}  // namespace avs

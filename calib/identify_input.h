#pragma once
// Where `avs identify` gets its data. For now: an observations file (YAML) holding the head
// file's path, per-camera intrinsics, frames with joint values, and corner observations with
// their target points. At merge this is replaced by the dataset loader + detections (the
// Dataset's head file, target corners per tag id, intrinsics per camera, frames{id, joints,
// images} and per-image TagDetection corners).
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

#include "calib/observation.h"
#include "model/io/head_file.h"

namespace avs {

struct IdentificationInput {
  io::HeadFile head_file;       // the nominal head (data.head points here)
  std::string head_text;        // its text, to write the as-built file from
  CaptureData data;
  std::vector<std::string> inputs;  // every file read (outputs must not overwrite them)
};

// Throws io::InputError (file, line, field) for mistakes in the files.
std::unique_ptr<IdentificationInput> LoadCaptureForIdentification(const std::string& dataset_path);

// Writes `data` in the format above (for tests and tools); head_path as it should be written.
std::string FormatObservationsFile(const CaptureData& data, const std::string& head_path);

}  // namespace avs

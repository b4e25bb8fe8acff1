#pragma once
// The parts of an as-built file that are not link errors: the identified target poses and the
// intrinsics, with σ (model/io/head_file.h AsBuiltTarget, AsBuiltIntrinsics), and the rule by
// which a command picks the intrinsics of an as-built head (docs/validation.md).
//
// This file is the one place that reads those fields of an IdentificationResult.
#include <vector>

#include "calib/camera_model.h"
#include "calib/identify.h"
#include "model/io/head_file.h"

namespace avs {

// Fills block->target (the first target when static), block->targets (every static or carried
// target) and block->intrinsics from an identification (σ NaN where undetermined;
// intrinsics `estimated` only with IdentifyOptions::estimate_intrinsics).
void AddTargetAndIntrinsics(const IdentificationResult& result, io::AsBuiltBlock* block);

CameraIntrinsics ToCameraIntrinsics(const io::AsBuiltIntrinsics& k);
io::AsBuiltIntrinsics FromCameraIntrinsics(const CameraIntrinsics& k, bool estimated);

// Per camera: the as-built file's intrinsics where the identification estimated them, else
// `dataset` (the capture's own). `used_as_built` (optional) says which per camera.
std::vector<CameraIntrinsics> IntrinsicsForModel(const io::AsBuiltBlock& block,
                                                 const std::vector<CameraIntrinsics>& dataset,
                                                 std::vector<bool>* used_as_built = nullptr);

}  // namespace avs

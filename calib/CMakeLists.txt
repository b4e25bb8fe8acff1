# avs_calib: AprilTag, chessboard and ChArUco targets, capture datasets, rendering, detection and identification.
# OpenCV, libapriltag and Ceres are linked here and nowhere below.
add_library(avs_calib
  apriltag_adapter.cc
  as_built.cc
  as_built_io.cc
  board.cc
  camera_files.cc
  capture_plan.cc
  dataset.cc
  dataset_import.cc
  detection.cc
  evaluate.cc
  folds.cc
  identifiability.cc
  identify.cc
  identify_layout.cc
  identify_cost.cc
  identify_input.cc
  plausibility.cc
  identify_report.cc
  image_io.cc
  lens.cc
  opencv_board_detect.cc
  overlay.cc
  pose_cost.cc
  pose_measurements.cc
  render.cc
  tag_corners.cc
  simulate.cc
  solver_logging.cc
  target.cc
)
add_library(avs::calib ALIAS avs_calib)
set_target_properties(avs_calib PROPERTIES EXPORT_NAME calib)
# OpenCV's imported targets carry their include directory. libapriltag's include dir holds a
# folder named common/; we include it as <apriltag/...> only inside calib/*.cc, never from our
# headers, so it stays PRIVATE.
target_link_libraries(avs_calib
  PUBLIC avs_model avs_model_io ${OpenCV_LIBS} Ceres::ceres
  PRIVATE apriltag::apriltag apriltag::apriltag-utils PNG::PNG JPEG::JPEG EXPAT::EXPAT)
# evaluate.cc and folds.cc write JSON reports. nlohmann-json is header-only and none of our
# headers include it, so users of the installed library do not need it.
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(avs_calib PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

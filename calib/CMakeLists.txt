# avs_calib: AprilTag targets, capture datasets, rendering, detection and identification.
# OpenCV, libapriltag and Ceres are linked here and nowhere below.
add_library(avs_calib
  apriltag_adapter.cc
  as_built.cc
  board.cc
  camera_model.cc
  dataset.cc
  detection.cc
  identifiability.cc
  identify.cc
  identify_cost.cc
  identify_input.cc
  identify_report.cc
  lens.cc
  render.cc
  simulate.cc
  target.cc
)
add_library(avs::calib ALIAS avs_calib)
set_target_properties(avs_calib PROPERTIES EXPORT_NAME calib)
# OpenCV's imported targets carry their include directory. libapriltag's include dir holds a
# folder named common/; we include it as <apriltag/...> only inside calib/*.cc, never from our
# headers, so it stays PRIVATE.
target_link_libraries(avs_calib
  PUBLIC avs_model avs_model_io ${OpenCV_LIBS} Ceres::ceres
  PRIVATE apriltag::apriltag apriltag::apriltag-utils)

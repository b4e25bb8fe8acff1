# avs_calib: AprilTag targets, capture datasets, rendering, detection and identification.
# OpenCV, libapriltag and Ceres are linked here and nowhere below.
file(GLOB AVS_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(AVS_CALIB_SOURCES)
  add_library(avs_calib ${AVS_CALIB_SOURCES})
  # libapriltag's include dir holds a folder named common/; we include it as <apriltag/...>
  # only inside calib/*.cc, never from our headers.
  target_link_libraries(avs_calib
    PUBLIC avs_model avs_model_io ${OpenCV_LIBS} Ceres::ceres
    PRIVATE apriltag::apriltag apriltag::apriltag-utils)
  target_include_directories(avs_calib PUBLIC ${OpenCV_INCLUDE_DIRS})
else()
  add_library(avs_calib INTERFACE)
  target_link_libraries(avs_calib INTERFACE avs_model avs_model_io)
endif()

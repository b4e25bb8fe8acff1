# avs_model: the numeric core. Eigen (and the standard library) only.
add_library(avs_model
  units.cc
  dh.cc
  head.cc
  kinematics.cc
  triangulation.cc
  worst_case.cc
  depth_error.cc
  sweep_domain.cc
  cost_tolerance.cc
  tolerance_plan.cc
  parallel.cc
  sweep.cc
  sensitivity.cc
  budget.cc
)
add_library(avs::model ALIAS avs_model)
set_target_properties(avs_model PROPERTIES EXPORT_NAME model)
target_include_directories(avs_model PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(avs_model PUBLIC Eigen3::Eigen Threads::Threads)
if(AVS_BUILD_IO)
  add_subdirectory(io)
endif()
add_subdirectory(optimize)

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
  sweep.cc
  sensitivity.cc
)
target_include_directories(avs_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avs_model PUBLIC Eigen3::Eigen Threads::Threads)
add_subdirectory(io)

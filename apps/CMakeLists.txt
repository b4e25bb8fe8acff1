# The `avs` executable: main.cc, shared flags, and one cmd_<name>.cc per subcommand (each
# registers itself with command.h; a new command is one more line in AVS_COMMAND_SOURCES).
# Command sources are compiled into the executable, not a library, so the linker keeps their
# registrars.
set(AVS_COMMAND_SOURCES
  cmd_check.cc
  cmd_dataset.cc
  cmd_design.cc
  cmd_detect.cc
  cmd_evaluate.cc
  cmd_export.cc
  cmd_identify.cc
  cmd_import.cc
  cmd_kinematics.cc
  cmd_optimize.cc
  cmd_plan_capture.cc
  cmd_report.cc
  cmd_simulate.cc
  cmd_target.cc
)
add_executable(avs main.cc flags.cc support_joints.cc support_study.cc ${AVS_COMMAND_SOURCES})
target_link_libraries(avs PRIVATE avs_model avs_model_io avs_optimize avs_calib gflags
                                  nlohmann_json::nlohmann_json)
target_include_directories(avs PRIVATE ${PROJECT_SOURCE_DIR})
if(AVS_BUILD_URDF)
  target_link_libraries(avs PRIVATE avs_urdf)
  target_compile_definitions(avs PRIVATE AVS_HAVE_URDF=1)
endif()
# --version prints the project version; `avs report` finds its script in the source tree (a
# build tree) or under the install prefix's share/avs (installed below).
include(GNUInstallDirs)
target_compile_definitions(avs PRIVATE AVS_VERSION="${PROJECT_VERSION}" AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                       AVS_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}")
install(PROGRAMS report/avs_report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/avs)

# The `avs` executable: main.cc, shared flags, and one cmd_<name>.cc per subcommand (each
# registers itself with command.h; a new command is one more line in AVS_COMMAND_SOURCES).
# Command sources are compiled into the executable, not a library, so the linker keeps their
# registrars.
set(AVS_COMMAND_SOURCES
  cmd_check.cc
  cmd_design.cc
  cmd_detect.cc
  cmd_identify.cc
  cmd_kinematics.cc
  cmd_optimize.cc
  cmd_simulate.cc
  cmd_target.cc
)
add_executable(avs main.cc flags.cc support_study.cc ${AVS_COMMAND_SOURCES})
target_link_libraries(avs PRIVATE avs_model avs_model_io avs_optimize avs_calib gflags
                                  nlohmann_json::nlohmann_json)
target_include_directories(avs PRIVATE ${PROJECT_SOURCE_DIR})

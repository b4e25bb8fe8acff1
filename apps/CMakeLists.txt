# The `avs` executable: main.cc, shared flags, and one cmd_<name>.cc per subcommand (each
# registers itself with command.h; a new command is one more line in one of the two lists
# below). Command sources are compiled into the executable or the module, not a static
# library, so the linker keeps their registrars.
#
# START-UP. OpenCV, Ceres and libapriltag cost ~30 ms CPU at every start (more than the whole
# of `avs help`): commands that need them go in AVS_CALIB_COMMAND_SOURCES, built into a module
# the executable loads only when one of them runs (apps/main.cc). The executable itself links
# with --as-needed, so a command in AVS_COMMAND_SOURCES that uses a light part of calib (check:
# calib/as_built.cc) does not bring those libraries in; tests/apps/startup_test.cc checks that
# none of them is a dependency of the executable.
set(AVS_COMMAND_SOURCES
  cmd_check.cc
  cmd_design.cc
  cmd_kinematics.cc
  cmd_optimize.cc
  cmd_report.cc
)
set(AVS_CALIB_COMMAND_SOURCES
  cmd_calibrate.cc
  cmd_dataset.cc
  cmd_detect.cc
  cmd_evaluate.cc
  cmd_export.cc
  cmd_identify.cc
  cmd_import.cc
  cmd_plan_capture.cc
  cmd_simulate.cc
  cmd_target.cc
)
set(avs_calib_commands_module avs-calib-commands.so)

# The registry, the shared flags and helpers, in both the executable and the build-time lister.
add_library(avs_app_core OBJECT command.cc flags.cc support_joints.cc)
target_link_libraries(avs_app_core PRIVATE avs_model avs_model_io gflags)
target_include_directories(avs_app_core PRIVATE ${PROJECT_SOURCE_DIR})

add_library(avs_calib_commands_objects OBJECT ${AVS_CALIB_COMMAND_SOURCES} calib_module.cc)
target_link_libraries(avs_calib_commands_objects PRIVATE avs_calib gflags nlohmann_json::nlohmann_json)
target_include_directories(avs_calib_commands_objects PRIVATE ${PROJECT_SOURCE_DIR})

# The module. Its undefined symbols (the registry, the shared flags, gflags) resolve against the
# executable, which exports its symbols (ENABLE_EXPORTS), when the module is loaded.
add_library(avs_calib_commands MODULE $<TARGET_OBJECTS:avs_calib_commands_objects>)
target_link_libraries(avs_calib_commands PRIVATE avs_calib gflags)
set_target_properties(avs_calib_commands PROPERTIES PREFIX "" SUFFIX "" OUTPUT_NAME ${avs_calib_commands_module})

# Lists the module's commands (name, summary) for `avs help`, at build time.
add_executable(avs_list_commands list_commands.cc $<TARGET_OBJECTS:avs_app_core>
                                 $<TARGET_OBJECTS:avs_calib_commands_objects>)
target_link_libraries(avs_list_commands PRIVATE avs_calib gflags)
# URDF (avs import/export urdf) where urdfdom was found (AVS_BUILD_URDF).
if(AVS_BUILD_URDF)
  target_link_libraries(avs_calib_commands_objects PRIVATE avs_urdf)
  target_compile_definitions(avs_calib_commands_objects PRIVATE AVS_HAVE_URDF=1)
  target_link_libraries(avs_calib_commands PRIVATE avs_urdf)
  target_link_libraries(avs_list_commands PRIVATE avs_urdf)
endif()
target_include_directories(avs_list_commands PRIVATE ${PROJECT_SOURCE_DIR})
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/calib_commands.inc
                   COMMAND avs_list_commands > ${CMAKE_CURRENT_BINARY_DIR}/calib_commands.inc.tmp
                   COMMAND ${CMAKE_COMMAND} -E rename ${CMAKE_CURRENT_BINARY_DIR}/calib_commands.inc.tmp
                           ${CMAKE_CURRENT_BINARY_DIR}/calib_commands.inc
                   DEPENDS avs_list_commands VERBATIM)

add_executable(avs main.cc support_study.cc ${AVS_COMMAND_SOURCES} $<TARGET_OBJECTS:avs_app_core>
                   ${CMAKE_CURRENT_BINARY_DIR}/calib_commands.inc)
target_link_libraries(avs PRIVATE avs_model avs_model_io avs_optimize avs_calib gflags
                                  nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_link_options(avs PRIVATE LINKER:--as-needed)
set_target_properties(avs PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(avs avs_calib_commands)
target_include_directories(avs PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
# --version prints the project version; `avs report` finds its script in the source tree (a
# build tree) or under the install prefix's share/avs (installed below).
include(GNUInstallDirs)
file(RELATIVE_PATH avs_module_dir_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR}/avs)
target_compile_definitions(avs PRIVATE AVS_VERSION="${PROJECT_VERSION}" AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                       AVS_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}"
                                       AVS_CALIB_COMMANDS_MODULE="${avs_calib_commands_module}"
                                       AVS_MODULE_DIR_FROM_BIN="${avs_module_dir_from_bin}")
install(PROGRAMS report/avs_report.py DESTINATION ${CMAKE_INSTALL_DATADIR}/avs)
install(TARGETS avs_calib_commands LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/avs)

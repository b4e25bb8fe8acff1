# The `avs` executable: main.cc, shared flags, and one cmd_<name>.cc per subcommand (each
# registers itself; adding a command needs no edit here). Command sources are compiled into the
# executable, not a library, so the linker keeps their registrars.
file(GLOB AVS_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
file(GLOB AVS_APP_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support_*.cc)
add_executable(avs main.cc flags.cc ${AVS_COMMAND_SOURCES} ${AVS_APP_SUPPORT_SOURCES})
target_link_libraries(avs PRIVATE avs_model avs_model_io avs_optimize avs_calib gflags)
target_include_directories(avs PRIVATE ${PROJECT_SOURCE_DIR})

include(GoogleTest)
# avs_add_test(NAME SOURCES... LIBS ...): one gtest binary, its tests registered with CTest.
function(avs_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

avs_add_test(model_tests
  SOURCES
    model/random_head.cc
    model/dh_test.cc
    model/kinematics_test.cc
    model/triangulation_test.cc
    model/worst_case_test.cc
  LIBS avs_model)

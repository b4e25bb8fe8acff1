include(GoogleTest)
# avs_add_test(NAME SOURCES... LIBS ...): one gtest binary, its tests registered with CTest.
# Tests run from the source root, so paths like datasets/heads/triclops.yaml work.
function(avs_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" AVS_BINARY="$<TARGET_FILE:avs>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120
                       PROPERTIES TIMEOUT 1800)
endfunction()

# Random heads and finite-difference helpers, shared by every test binary.
add_library(avs_test_support STATIC model/random_head.cc)
target_link_libraries(avs_test_support PUBLIC avs_model)
target_include_directories(avs_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/model)

# One binary per layer; each globs its folder's *_test.cc.
file(GLOB MODEL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/model/*_test.cc)
avs_add_test(model_tests SOURCES ${MODEL_TEST_SOURCES} LIBS avs_model avs_model_io avs_optimize avs_test_support)

file(GLOB CALIB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/calib/*_test.cc)
if(CALIB_TEST_SOURCES)
  avs_add_test(calib_tests SOURCES ${CALIB_TEST_SOURCES} calib/random_capture.cc LIBS avs_calib avs_test_support)
endif()

file(GLOB APP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*_test.cc)
if(APP_TEST_SOURCES)
  avs_add_test(app_tests SOURCES ${APP_TEST_SOURCES} LIBS avs_model avs_model_io avs_test_support)
  add_dependencies(app_tests avs)
endif()

if(AVS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # Every tests/benchmarks/<name>_benchmark.cc becomes its own program (not run by CTest).
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/*_benchmark.cc)
  foreach(src ${BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE avs_calib avs_model avs_model_io avs_optimize avs_test_support benchmark::benchmark)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
  endforeach()
endif()

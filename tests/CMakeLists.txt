include(GoogleTest)
# avs_add_test(NAME SOURCES... LIBS ...): one gtest binary, its tests registered with CTest.
# Tests run from the source root, so paths like datasets/heads/triclops.yaml work.
# A test whose suite or name contains "Slow" (e.g. VerdictStatisticsSlow.*) gets the CTest label
# `slow`: `ctest -LE slow` is the quick suite, `ctest -L slow` the rest, plain `ctest` all.
function(avs_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET avs)
    target_compile_definitions(${name} PRIVATE AVS_BINARY="$<TARGET_FILE:avs>")
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120
                       TEST_FILTER "-*Slow*" PROPERTIES TIMEOUT 600)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120
                       TEST_FILTER "*Slow*" PROPERTIES TIMEOUT 1800 LABELS slow)
endfunction()

# Random heads and finite-difference helpers, shared by every test binary.
add_library(avs_test_support STATIC model/random_head.cc)
target_link_libraries(avs_test_support PUBLIC avs_model)
target_include_directories(avs_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/model)

# One binary per layer. A new test file is one more line here.
set(MODEL_TEST_SOURCES
  model/budget_test.cc
  model/cost_tolerance_test.cc
  model/dh_test.cc
  model/kinematics_test.cc
  model/parallel_test.cc
  model/triangulation_test.cc
  model/worst_case_reference.cc
  model/worst_case_test.cc
)
set(MODEL_TEST_LIBS avs_model avs_optimize avs_test_support)
if(AVS_BUILD_IO)
  # These read the shipped head and plan files.
  list(APPEND MODEL_TEST_SOURCES
    model/as_built_block_test.cc
    model/atomic_file_test.cc
    model/head_file_test.cc
    model/parse_number_test.cc
    model/optimize_test.cc
    model/sweep_test.cc
    model/triclops_test.cc
  )
  list(APPEND MODEL_TEST_LIBS avs_model_io)
endif()
avs_add_test(model_tests SOURCES ${MODEL_TEST_SOURCES} LIBS ${MODEL_TEST_LIBS})

# calib's tests also run `avs simulate`, `avs detect` and `avs identify`. They link OpenCV's
# imgcodecs (avs does not: calib/image_io.h), as the reference decoder and encoder.
find_package(OpenCV 4 REQUIRED COMPONENTS imgcodecs)
if(AVS_BUILD_APPS)
  avs_add_test(calib_tests
    SOURCES
      calib/apriltag_adapter_test.cc
      calib/apriltag_photos_test.cc
      calib/arrangement_calibrate_test.cc
      calib/arrangement_cost_test.cc
      calib/arrangement_datasets_test.cc
      calib/arrangement_placement_test.cc
      calib/arrangement_test.cc
      calib/board_paper_test.cc
      calib/board_kinds_dataset_test.cc
      calib/board_kinds_test.cc
      calib/board_test.cc
      calib/camera_files_test.cc
      calib/capture_plan_test.cc
      calib/capture_plan_statistics_test.cc
      calib/calibrate_render_test.cc
      calib/camera_model_test.cc
      calib/dataset_import_test.cc
      calib/dataset_test.cc
      calib/detection_test.cc
      calib/dataset_commit_test.cc
      calib/evaluate_test.cc
      calib/folds_test.cc
      calib/hostile_input_test.cc
      calib/identify_cost_test.cc
      calib/identify_dataset_test.cc
      calib/identify_io_test.cc
      calib/identify_solve_test.cc
      calib/identify_test.cc
      calib/identify_threads_test.cc
      calib/image_io_test.cc
      calib/lens_test.cc
      calib/overlay_test.cc
      calib/pose_cost_test.cc
      calib/pose_measurements_test.cc
      calib/pose_simulation.cc
      calib/pose_solve_test.cc
      calib/random_capture.cc
      calib/render_test.cc
      calib/simulate_test.cc
      calib/solver_logging_test.cc
      calib/target_test.cc
      calib/verdict_statistics_test.cc
      calib/verdict_adversarial_test.cc
      calib/random_head_pipeline_test.cc
    LIBS avs_calib avs_test_support opencv_imgcodecs)
  add_dependencies(calib_tests avs)
endif()

if(AVS_BUILD_APPS)
  avs_add_test(app_tests
    SOURCES
      apps/design_cli_test.cc
      apps/exit_status_test.cc
      apps/hostile_input_test.cc
      apps/main_job_test.cc
      apps/optimize_cli_test.cc
      apps/startup_test.cc
      apps/terminal_test.cc
      apps/validation_cli_test.cc
      apps/check_adversarial_test.cc
      apps/random_head_design_test.cc
    LIBS avs_model avs_model_io avs_test_support nlohmann_json::nlohmann_json)
  add_dependencies(app_tests avs)
endif()

if(AVS_BUILD_URDF)
  set(URDF_TEST_SOURCES urdf/urdf_import_test.cc)
  set(URDF_TEST_LIBS avs_urdf avs_model avs_model_io urdfdom::urdfdom_model)
  if(AVS_BUILD_APPS)
    # The whole path: import, simulate, identify, check, export (runs `avs`).
    list(APPEND URDF_TEST_SOURCES urdf/urdf_workflow_test.cc)
    list(APPEND URDF_TEST_LIBS avs_calib)
  endif()
  avs_add_test(urdf_tests SOURCES ${URDF_TEST_SOURCES} LIBS ${URDF_TEST_LIBS})
  if(AVS_BUILD_APPS)
    add_dependencies(urdf_tests avs)
  endif()
endif()

# The installed package works from another project (find_package(avs); the consumer uses every
# library layer). Not under sanitizers:
# the consumer would need the same -fsanitize link flags.
if(AVS_BUILD_CALIB AND NOT AVS_SANITIZE)
  add_test(NAME Install.Consumer
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run ${PROJECT_BINARY_DIR})
  # About 20-30 s (an install and a CMake configure that finds Ceres and OpenCV): slow.
  set_tests_properties(Install.Consumer PROPERTIES TIMEOUT 300 LABELS slow)
endif()

if(AVS_BUILD_BENCHMARKS AND AVS_BUILD_CALIB)
  find_package(benchmark REQUIRED)
  # Each benchmark is its own program (not run by CTest), built into build/tests/benchmarks/.
  # Whole-process CPU and peak RSS, alternating runs (docs/performance.md, start-up).
  add_executable(alternate benchmarks/alternate.cc)
  set_target_properties(alternate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
  foreach(name capture_plan_benchmark detect_benchmark identify_benchmark sweep_benchmark)
    add_executable(${name} benchmarks/${name}.cc)
    target_link_libraries(${name} PRIVATE avs_calib avs_model avs_model_io avs_optimize avs_test_support benchmark::benchmark)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
  endforeach()
  # Every identification result at full precision, to compare two builds (compare_identify.py).
  add_executable(identify_dump benchmarks/identify_dump.cc calib/random_capture.cc)
  target_link_libraries(identify_dump PRIVATE avs_calib avs_model avs_model_io avs_test_support)
  target_include_directories(identify_dump PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(identify_dump PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(identify_dump PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
endif()

# The fair C++ baseline of the design sweep (issue 15): built only where Orocos KDL is installed.
find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND AND AVS_BUILD_IO)
  add_executable(kdl_sweep benchmarks/kdl_sweep.cc)
  target_include_directories(kdl_sweep PRIVATE ${PROJECT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(kdl_sweep PRIVATE avs_model_io avs_model ${orocos_kdl_LIBRARIES})
  set_target_properties(kdl_sweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/benchmarks)
  if(TARGET app_tests)  # the baseline must compute what avs design computes before it is timed
    target_compile_definitions(app_tests PRIVATE AVS_KDL_SWEEP="$<TARGET_FILE:kdl_sweep>")
    add_dependencies(app_tests kdl_sweep)
  endif()
endif()

option(AVS_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)
if(AVS_FUZZ)
  add_subdirectory(fuzz)
endif()

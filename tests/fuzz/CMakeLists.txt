# libFuzzer targets for every loader (issue 16; tests/fuzz/README.md). Built when AVS_FUZZ is ON,
# with clang; every library is then compiled for the fuzzer too (fuzzer-no-link instruments
# coverage), under ASan and UBSan (AVS_SANITIZE):
#   CXX=clang++ cmake -S . -B build-fuzz -DAVS_FUZZ=ON -DAVS_SANITIZE=ON -DAVS_BUILD_BENCHMARKS=OFF \
#       -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link
#   tests/fuzz/run build-fuzz 60      # every target for 60 s each
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AVS_FUZZ needs clang (libFuzzer): configure with CXX=clang++")
endif()
set(AVS_FUZZ_TARGETS head as_built plan optimize_plan target number yaml dataset detections observations simulation
    camera_file joint_log poses)
if(AVS_BUILD_URDF)
  list(APPEND AVS_FUZZ_TARGETS urdf)
endif()
foreach(t ${AVS_FUZZ_TARGETS})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cc)
  if(t STREQUAL "optimize_plan")
    set(src ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_plan.cc)
  endif()
  add_executable(fuzz_${t} ${src})
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(fuzz_${t} PRIVATE AVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(t STREQUAL "urdf")
    target_link_libraries(fuzz_${t} PRIVATE avs_urdf avs_model_io avs_model urdfdom::urdfdom_model)
  elseif(t MATCHES "^(head|as_built|plan|optimize_plan|number|yaml)$")
    target_link_libraries(fuzz_${t} PRIVATE avs_model_io avs_model)  # model/io only: quick to build
  else()
    target_link_libraries(fuzz_${t} PRIVATE avs_calib avs_model_io avs_model)
  endif()
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()
add_custom_target(fuzz)
foreach(t ${AVS_FUZZ_TARGETS})
  add_dependencies(fuzz fuzz_${t})
endforeach()

cmake_minimum_required(VERSION 3.25)
project(avs VERSION 0.1.0 LANGUAGES CXX)

# avs: design, build-time identification and tolerance costing of active stereo vision heads.
# Layers (lower never include upper):  model -> model/io -> calib -> apps.
#   model     the numeric core: DH kinematics, Wu's error model (M1..M4), triangulation,
#             sweeps, sensitivity, cost-tolerance models.  Links Eigen only.
#   model/io  YAML head files and tolerance plans (yaml-cpp), with file:line errors.
#   calib     AprilTag targets, capture datasets, detection, identification (OpenCV,
#             libapriltag, Ceres).
#   apps      the `avs` executable: thin subcommands over the libraries.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AVS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AVS_BUILD_TESTS "Build the tests" ON)
option(AVS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

add_compile_options(-Wall -Wextra)
if(AVS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(gflags REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(apriltag REQUIRED)

add_subdirectory(model)
add_subdirectory(calib)
add_subdirectory(apps)

if(AVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

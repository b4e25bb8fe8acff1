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
# Each layer above model can be switched off (AVS_BUILD_IO / _CALIB / _APPS); a dependency is
# looked for only when the layer that needs it is built, so `model` builds with Eigen alone:
#   cmake -S . -B build-model -DAVS_BUILD_IO=OFF
# Installed, the libraries are found from another project with find_package(avs) as avs::model,
# avs::model_io, avs::optimize and avs::calib (tests/consumer/ is such a project).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(CMakeDependentOption)
option(AVS_BUILD_IO "Build model/io (head files and plans; needs yaml-cpp)" ON)
# calib reads head and target files (needs io); avs has detect/identify/check (needs calib).
cmake_dependent_option(AVS_BUILD_CALIB
  "Build calib (targets, detection, identification; needs OpenCV, libapriltag, Ceres)" ON
  "AVS_BUILD_IO" OFF)
cmake_dependent_option(AVS_BUILD_APPS "Build the avs executable (needs gflags, nlohmann-json)" ON
  "AVS_BUILD_CALIB" OFF)
# URDF import/export (urdf/): needs urdfdom; `avs import urdf` and `avs export urdf` need it.
cmake_dependent_option(AVS_BUILD_URDF "Build urdf (URDF import/export; needs liburdfdom-dev)" ON
  "AVS_BUILD_IO" OFF)
option(AVS_BUILD_TESTS "Build the tests" ON)
option(AVS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(AVS_WERROR "Treat compiler warnings as errors" OFF)
# OFF; ON or "address" (ASan + UBSan); "thread" (TSan, for model/parallel.h and its users).
set(AVS_SANITIZE OFF CACHE STRING "Sanitizers: OFF, ON/address (ASan+UBSan), thread (TSan)")
set_property(CACHE AVS_SANITIZE PROPERTY STRINGS OFF ON address thread)

add_compile_options(-Wall -Wextra)
# The static libraries also go into apps/' module (the commands that need OpenCV and Ceres,
# loaded only when they run: apps/CMakeLists.txt), so they are position-independent. No
# semantic interposition: calls inside a library stay direct and inlinable, as in an executable.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
if(AVS_WERROR)
  add_compile_options(-Werror)
endif()
string(TOLOWER "${AVS_SANITIZE}" avs_sanitize)
if(avs_sanitize STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(avs_sanitize STREQUAL "address" OR AVS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan Eigen switches to its own aligned malloc (Memory.h tests __SANITIZE_ADDRESS__),
  # while the prebuilt libceres uses plain malloc: a matrix allocated on one side and freed on
  # the other is a bad free. glibc's (and ASan's) malloc is 16-byte aligned on x86-64, so keep
  # Eigen's normal choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Dependencies, each where its layer is built. The same list is repeated (as find_dependency)
# in cmake/avsConfig.cmake.in for projects that use the installed libraries.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
if(AVS_BUILD_IO)
  find_package(yaml-cpp REQUIRED)
endif()
if(AVS_BUILD_URDF)
  find_package(urdfdom REQUIRED)
endif()
if(AVS_BUILD_CALIB)
  find_package(Ceres 2.1 REQUIRED)
  # Not imgcodecs: on Debian it pulls GDAL and ~120 more shared libraries into every command's
  # start-up (0.15 s CPU, 40 MiB). calib/image_io.cc reads and writes PNG and JPEG through
  # libpng and libjpeg directly, the libraries imgcodecs itself uses for them.
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d aruco)
  find_package(PNG REQUIRED)
  find_package(JPEG REQUIRED)
  # OpenCV XML camera files are read with expat (calib/camera_files.cc), not cv::FileStorage,
  # whose XML parser crashes on some malformed files (fuzz_camera_file).
  find_package(EXPAT REQUIRED)
  find_package(apriltag REQUIRED)
endif()
if(AVS_BUILD_APPS)
  find_package(gflags REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
endif()

include(GNUInstallDirs)
add_subdirectory(model)
if(AVS_BUILD_URDF)
  add_subdirectory(urdf)
endif()
if(AVS_BUILD_CALIB)
  add_subdirectory(calib)
endif()
if(AVS_BUILD_APPS)
  add_subdirectory(apps)
endif()

include(cmake/install.cmake)

if(AVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# A project outside avs that uses the installed package: find_package(avs) and link its targets.
# Configured, built and run by tests/consumer/run (CTest: Install.Consumer).
cmake_minimum_required(VERSION 3.25)
project(avs_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(avs 0.1 REQUIRED COMPONENTS IO CALIB OPTIONAL_COMPONENTS URDF)
add_executable(avs_consumer consumer.cc)
target_link_libraries(avs_consumer PRIVATE avs::model avs::model_io avs::calib)
# The URDF layer where the avs build had urdfdom (AVS_BUILD_URDF); tests/consumer/run says which.
if(avs_URDF_FOUND)
  target_link_libraries(avs_consumer PRIVATE avs::urdf)
  target_compile_definitions(avs_consumer PRIVATE AVS_CONSUMER_URDF)
endif()

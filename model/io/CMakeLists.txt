# avs_model_io: files a person writes (head files, tolerance plans) and atomic output.
# yaml-cpp reports line and column of every node, which our file:line:field errors need.
file(GLOB AVS_MODEL_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(avs_model_io ${AVS_MODEL_IO_SOURCES})
target_link_libraries(avs_model_io PUBLIC avs_model yaml-cpp nlohmann_json::nlohmann_json)

# avs_model_io: files a person writes (head files, tolerance plans) and atomic output.
# yaml-cpp reports line and column of every node, which our file:line:field errors need.
add_library(avs_model_io
  yaml_node.cc
  head_file.cc
  plan_file.cc
  atomic_file.cc
)
target_link_libraries(avs_model_io PUBLIC avs_model yaml-cpp)

# avs_model_io: files a person writes (head files, tolerance plans) and atomic output.
# yaml-cpp reports line and column of every node, which our file:line:field errors need.
# (PUBLIC while yaml_node.h includes <yaml-cpp/yaml.h>.) No JSON here: nlohmann is linked by
# the code that writes JSON (apps).
add_library(avs_model_io
  atomic_file.cc
  head_file.cc
  head_writer.cc
  parse_number.cc
  plan_file.cc
  yaml_node.cc
)
add_library(avs::model_io ALIAS avs_model_io)
set_target_properties(avs_model_io PROPERTIES EXPORT_NAME model_io)
target_link_libraries(avs_model_io PUBLIC avs_model yaml-cpp)

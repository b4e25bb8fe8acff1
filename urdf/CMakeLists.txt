# avs_urdf: URDF in and out (urdf/urdf_head.h). urdfdom is the maintained URDF parser (ROS's own,
# Debian's liburdfdom-dev) and brings TinyXML, which the export uses to rewrite origins while
# keeping the rest of the file. Optional (AVS_BUILD_URDF) so nothing else needs it.
add_library(avs_urdf urdf_head.cc)
add_library(avs::urdf ALIAS avs_urdf)
set_target_properties(avs_urdf PROPERTIES EXPORT_NAME urdf)
target_include_directories(avs_urdf PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(avs_urdf PUBLIC avs_model avs_model_io PRIVATE urdfdom::urdfdom_model)

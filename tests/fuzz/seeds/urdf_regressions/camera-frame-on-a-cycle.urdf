<?xml version="1.0"?>
<robot name="cycle">
  <link name="base_link"/>
  <link name="right_camera_optical_frame"/>
  <link name="left_camera_optical_frame"/>
  <link name="island"/>
  <joint name="right_mount" type="fixed">
    <parent link="base_link"/><child link="right_camera_optical_frame"/>
    <origin xyz="0 -0.06 0.1" rpy="-1.5707963 0 -1.5707963"/>
  </joint>
  <joint name="there" type="fixed">
    <parent link="left_camera_optical_frame"/><child link="island"/>
  </joint>
  <joint name="back" type="fixed">
    <parent link="island"/><child link="left_camera_optical_frame"/>
  </joint>
</robot>

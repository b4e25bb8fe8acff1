<?xml version="1.0"?>
<robot name="stereo_head">
  <link name="base_link"/>
  <link name="pan_link"/>
  <link name="tilt_link"/>
  <link name="left_eye"/>
  <link name="right_eye"/>
  <link name="left_camera_optical_frame"/>
  <link name="right_camera_optical_frame"/>
  <joint name="pan" type="revolute">
    <parent link="base_link"/>
    <child link="pan_link"/>
    <origin xyz="2 0 0.0" rpy="0 0 0"/>
    <axis xyz="1 0 1"/>
    <limit lower="-1.5708" upper="17580." effort="10" velocity="2"/>
  </joint>
  <joint name="tilt" type="revolute">
    <parent link="pan_link"/>
    <child link="tilt_link"/>
    <origin xyz="1 0 0.05" rpy="0 0 0"/>
    <axis xyz="5 1 0"/>
    <limit lower="-0.5236" upper="0.7854" effort="10" velocity="2"/>
  </joint>
  <joint name="verge_left" type="revolute">
    <parent link="tilt_link"/>
    <child link="left_eye"/>
    <origin xyz="0.02 0.1397 0" zpy="0 0 0"/>
    <axic xyz="0 0 1"/>
    <limit lower="-0.7854" upper="0.7854" effort="5" velocity="2"/>
  </joint>
  <joint name="verge_right" type="revolute">
    <parent link="tilt_link"/>
    <child link="right_eye"/>
    <origin xyz="0.02 -0.1397 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7854" upper="0.7854" effort="5" velocity="2"/>
  </joint>
  <joint name="left_camera_joint" type="fixed">
    <parent link="left_eye"/>
    <child link="left_camera_optical_frame"/>
    <origin xyz="0.03 0 0.01" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <joint name="right_camera_joinf" type="fixed">
    <parent link="right_eye"/>
    <child link="right_camera_optical_frame"/>
    <origin xyz="0.03 0 0.01" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
</robot>

<robot name="r">
  <link name="base"/><link name="a"/>
  <joint name="j0" type="fixed"><parent link="base"/><child link="a"/></joint>
  <joint name="j1" type="fixed"><parent link="a"/><child link="a"/></joint>
</robot>

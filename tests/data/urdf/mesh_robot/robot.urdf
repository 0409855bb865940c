<?xml version="1.0"?>
<!-- Two-link robot whose collision meshes exist: a relative OBJ path and a package:// STL
     resolved through the ancestor folder named mesh_robot. -->
<robot name="mesh_robot">
  <link name="base"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><mesh filename="meshes/box.obj" scale="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm">
    <visual><geometry><cylinder radius="0.03" length="0.3"/></geometry></visual>
    <collision><geometry><mesh filename="package://mesh_robot/meshes/tetra.stl"/></geometry></collision>
    <collision><origin xyz="0 0 0.3" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="wheel"><collision><geometry><capsule radius="0.02" length="0.1"/></geometry></collision></link>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="0" upper="0.5" effort="10" velocity="0.3"/></joint>
  <joint name="spin" type="continuous"><parent link="arm"/><child link="wheel"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit effort="1" velocity="3"/></joint>
</robot>

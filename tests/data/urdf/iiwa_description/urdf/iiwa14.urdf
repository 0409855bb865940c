<?xml version="1.0" ?>
<!-- Test file shaped like a simulator-shipped KUKA LBR iiwa 14 URDF (meshes absent). -->
<robot name="lbr_iiwa">
  <link name="world"/>
  <joint name="world_to_base" type="fixed"><parent link="world"/><child link="lbr_iiwa_link_0"/></joint>
  <link name="lbr_iiwa_link_0">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_0.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_0.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_1">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_1.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_1.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_2">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_2.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_2.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_3">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_3.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_3.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_4">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_4.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_4.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_5">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_5.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_5.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_6">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_6.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_6.stl"/></geometry></collision>
  </link>
  <link name="lbr_iiwa_link_7">
    <inertial><origin rpy="0 0 0" xyz="0 0 0.07"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <visual><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_7.stl"/></geometry><material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material></visual>
    <collision><origin rpy="0 0 0" xyz="0 0 0"/><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_7.stl"/></geometry></collision>
  </link>
  <joint name="lbr_iiwa_joint_1" type="revolute">
    <parent link="lbr_iiwa_link_0"/><child link="lbr_iiwa_link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0.1575"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.967060" upper="2.967060" velocity="1.483530"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_1"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_1"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_2" type="revolute">
    <parent link="lbr_iiwa_link_1"/><child link="lbr_iiwa_link_2"/>
    <origin rpy="0 0 0" xyz="0 0 0.2025"/>
    <axis xyz="0 1 0"/>
    <limit effort="300" lower="-2.094395" upper="2.094395" velocity="1.483530"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_2"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_2"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_3" type="revolute">
    <parent link="lbr_iiwa_link_2"/><child link="lbr_iiwa_link_3"/>
    <origin rpy="0 0 0" xyz="0 0 0.2045"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.967060" upper="2.967060" velocity="1.745329"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_3"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_3"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_4" type="revolute">
    <parent link="lbr_iiwa_link_3"/><child link="lbr_iiwa_link_4"/>
    <origin rpy="0 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 -1 0"/>
    <limit effort="300" lower="-2.094395" upper="2.094395" velocity="1.308997"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_4"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_4"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_5" type="revolute">
    <parent link="lbr_iiwa_link_4"/><child link="lbr_iiwa_link_5"/>
    <origin rpy="0 0 0" xyz="0 0 0.1845"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.967060" upper="2.967060" velocity="2.268928"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_5"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_5"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_6" type="revolute">
    <parent link="lbr_iiwa_link_5"/><child link="lbr_iiwa_link_6"/>
    <origin rpy="0 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 1 0"/>
    <limit effort="300" lower="-2.094395" upper="2.094395" velocity="2.356194"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_6"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_6"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <joint name="lbr_iiwa_joint_7" type="revolute">
    <parent link="lbr_iiwa_link_6"/><child link="lbr_iiwa_link_7"/>
    <origin rpy="0 0 0" xyz="0 0 0.081"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-3.054326" upper="3.054326" velocity="2.356194"/>
    <dynamics damping="0.5"/>
  </joint>
  <transmission name="lbr_iiwa_tran_7"><type>transmission_interface/SimpleTransmission</type><joint name="lbr_iiwa_joint_7"><hardwareInterface>PositionJointInterface</hardwareInterface></joint></transmission>
  <link name="lbr_iiwa_link_ee"/>
  <joint name="lbr_iiwa_joint_ee" type="fixed"><parent link="lbr_iiwa_link_7"/><child link="lbr_iiwa_link_ee"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
  <gazebo reference="lbr_iiwa_link_1"><mu1>0.2</mu1></gazebo>
</robot>

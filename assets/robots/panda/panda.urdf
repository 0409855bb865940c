<?xml version="1.0"?>
<!-- Franka Emika Panda, written by imagine-tamp's generate_panda_urdf.py from Franka's
     published modified-DH table and datasheet limits. Collision geometry: spheres.
     Acceleration limits (rad/s^2, not expressible in URDF): 15 7.5 10 12.5 15 20 20. -->
<robot name="panda">
  <material name="panda_white"><color rgba="0.9 0.9 0.9 1"/></material>
  <link name="panda_link0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.9"/>
      <inertia ixx="0.0087" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.0087"/>
    </inertial>
    <visual>
      <origin xyz="-0.045 0 0.05" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.085" length="0.09"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.08"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link0_sphere0">
      <origin xyz="-0.09 0 0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
    <collision name="panda_link0_sphere1">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
    <collision name="panda_link0_sphere2">
      <origin xyz="0 0 0.13" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0081" ixy="0" ixz="0" iyy="0.0081" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.19"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0275 0" rpy="-1.5707963268 0 0"/>
      <geometry><cylinder radius="0.06" length="0.055"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link1_sphere0">
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link1_sphere1">
      <origin xyz="0 0 -0.1266666667" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link1_sphere2">
      <origin xyz="0 0 -0.0633333333" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link1_sphere3">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision name="panda_link1_sphere4">
      <origin xyz="0 -0.055 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0081" ixy="0" ixz="0" iyy="0.0081" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.11"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.075 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.06" length="0.15"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link2_sphere0">
      <origin xyz="0 0 -0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_sphere1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_sphere2">
      <origin xyz="0 0 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_sphere3">
      <origin xyz="0 -0.075 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link2_sphere4">
      <origin xyz="0 -0.15 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.0072" ixy="0" ixz="0" iyy="0.0072" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.055" length="0.0825"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0.0825 0 0" rpy="-1.5707963268 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link3_sphere0">
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link3_sphere1">
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link3_sphere2">
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link3_sphere3">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link3_sphere4">
      <origin xyz="0.04125 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link3_sphere5">
      <origin xyz="0.0825 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link3_sphere6">
      <origin xyz="0.0825 -0.05 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link3_sphere7">
      <origin xyz="0.0825 0.05 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.4"/>
      <inertia ixx="0.0072" ixy="0" ixz="0" iyy="0.0072" iyz="0" izz="0.0072"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="-0.04125 0.05 0" rpy="-0.8809962821 -1.5707963268 0"/>
      <geometry><cylinder radius="0.055" length="0.1296389216"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link4_sphere0">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link4_sphere1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link4_sphere2">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link4_sphere3">
      <origin xyz="-0.04125 0.05 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link4_sphere4">
      <origin xyz="-0.0825 0.1 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0081" ixy="0" ixz="0" iyy="0.0081" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.25"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 0.075 -0.165" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.13"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link5_sphere0">
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_sphere1">
      <origin xyz="0 0 -0.2075" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_sphere2">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_sphere3">
      <origin xyz="0 0 -0.0825" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_sphere4">
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <collision name="panda_link5_sphere5">
      <origin xyz="0 0.075 -0.23" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="panda_link5_sphere6">
      <origin xyz="0 0.075 -0.1866666667" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="panda_link5_sphere7">
      <origin xyz="0 0.075 -0.1433333333" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision name="panda_link5_sphere8">
      <origin xyz="0 0.075 -0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0045"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.075"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0.044 0 0" rpy="0 1.5707963268 0"/>
      <geometry><cylinder radius="0.05" length="0.088"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_link6_sphere0">
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link6_sphere1">
      <origin xyz="0 0 -0.0075" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link6_sphere2">
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision name="panda_link6_sphere3">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="panda_link6_sphere4">
      <origin xyz="0.044 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <collision name="panda_link6_sphere5">
      <origin xyz="0.088 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.048" length="0.115"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0.04 0.04 0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </visual>
    <collision name="panda_link7_sphere0">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.048"/></geometry>
    </collision>
    <collision name="panda_link7_sphere1">
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><sphere radius="0.048"/></geometry>
    </collision>
    <collision name="panda_link7_sphere2">
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><sphere radius="0.048"/></geometry>
    </collision>
    <collision name="panda_link7_sphere3">
      <origin xyz="0.04 0.04 0.075" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <link name="panda_link8">
  </link>
  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0021"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="-1.5707963268 0 0"/>
      <geometry><cylinder radius="0.035" length="0.15"/></geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.055" rpy="-1.5707963268 0 0"/>
      <geometry><cylinder radius="0.025" length="0.14"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_hand_sphere0">
      <origin xyz="0 -0.075 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_hand_sphere1">
      <origin xyz="0 -0.0375 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_hand_sphere2">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_hand_sphere3">
      <origin xyz="0 0.0375 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_hand_sphere4">
      <origin xyz="0 0.075 0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
    <collision name="panda_hand_sphere5">
      <origin xyz="0 -0.07 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="panda_hand_sphere6">
      <origin xyz="0 -0.042 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="panda_hand_sphere7">
      <origin xyz="0 -0.014 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="panda_hand_sphere8">
      <origin xyz="0 0.014 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="panda_hand_sphere9">
      <origin xyz="0 0.042 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision name="panda_hand_sphere10">
      <origin xyz="0 0.07 0.055" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <link name="panda_hand_tcp">
  </link>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="0.000045" ixy="0" ixz="0" iyy="0.000045" iyz="0" izz="0.000045"/>
    </inertial>
    <visual>
      <origin xyz="0 0.012 0.0265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.037"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_leftfinger_sphere0">
      <origin xyz="0 0.012 0.008" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_leftfinger_sphere1">
      <origin xyz="0 0.012 0.0203333333" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_leftfinger_sphere2">
      <origin xyz="0 0.012 0.0326666667" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_leftfinger_sphere3">
      <origin xyz="0 0.012 0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="0.000045" ixy="0" ixz="0" iyy="0.000045" iyz="0" izz="0.000045"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.012 0.0265" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.037"/></geometry>
      <material name="panda_white"/>
    </visual>
    <collision name="panda_rightfinger_sphere0">
      <origin xyz="0 -0.012 0.008" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_rightfinger_sphere1">
      <origin xyz="0 -0.012 0.0203333333" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_rightfinger_sphere2">
      <origin xyz="0 -0.012 0.0326666667" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
    <collision name="panda_rightfinger_sphere3">
      <origin xyz="0 -0.012 0.045" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981634"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="70" velocity="0.05"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="70" velocity="0.05"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>
  <!-- 64 collision spheres -->
</robot>

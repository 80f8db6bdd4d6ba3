<?xml version="1.0"?>
<!-- Fully actuated hexarotor (six propellers fixedly tilted by +-20 deg about
     their radial arms, alternating) with a 3-DoF arm hanging below the base.
     Parameters and their sources: book/src/modelling.md. Rotor and motor
     data that URDF cannot hold are in hexarotor_arm.toml. -->
<robot name="hexarotor_arm">

  <!-- The vehicle: origin at its centre of mass, z up. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.0115" ixy="0" ixz="0" iyy="0.0114" iyz="0" izz="0.0194"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.12" length="0.06"/></geometry>
    </visual>
  </link>

  <!-- Rotor frames: origin at the propeller hub, z axis = thrust direction.
       rpy = (tilt, 0, psi): yaw to the arm direction psi, then roll by the
       tilt about the radial arm. Massless frames (their mass is in the base). -->
  <link name="rotor_1">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_1"/>
    <origin xyz="0.39 0 0" rpy="0.349065850398866 0 0"/>
  </joint>
  <link name="rotor_2">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_2"/>
    <origin xyz="0.195 0.337749907475931 0" rpy="-0.349065850398866 0 1.047197551196598"/>
  </joint>
  <link name="rotor_3">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_3"/>
    <origin xyz="-0.195 0.337749907475931 0" rpy="0.349065850398866 0 2.094395102393195"/>
  </joint>
  <link name="rotor_4">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_4"/>
    <origin xyz="-0.39 0 0" rpy="-0.349065850398866 0 3.141592653589793"/>
  </joint>
  <link name="rotor_5">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_5"/>
    <origin xyz="-0.195 -0.337749907475931 0" rpy="0.349065850398866 0 4.188790204786391"/>
  </joint>
  <link name="rotor_6">
    <visual>
      <geometry><cylinder radius="0.127" length="0.005"/></geometry>
    </visual>
  </link>
  <joint name="rotor_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rotor_6"/>
    <origin xyz="0.195 -0.337749907475931 0" rpy="-0.349065850398866 0 5.235987755982989"/>
  </joint>

  <!-- The arm: three servo-driven revolute joints (yaw, shoulder pitch,
       elbow pitch). Links hang along -z at zero position; inertias are
       those of solid cylinders of the given length and radius. -->
  <joint name="arm_joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="arm_link_1"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="6.0" velocity="6.6"/>
  </joint>
  <link name="arm_link_1">
    <inertial>
      <origin xyz="0 0 -0.085" rpy="0 0 0"/>
      <mass value="0.41"/>
      <inertia ixx="1.051479e-03" ixy="0" ixz="0" iyy="1.051479e-03" iyz="0" izz="1.281250e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.17"/></geometry>
    </visual>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0 0 -0.17" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.75" upper="1.75" effort="6.0" velocity="6.6"/>
  </joint>
  <link name="arm_link_2">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="0.28"/>
      <inertia ixx="2.128000e-03" ixy="0" ixz="0" iyy="2.128000e-03" iyz="0" izz="5.600000e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry>
    </visual>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/>
    <child link="arm_link_3"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3" upper="2.3" effort="6.0" velocity="6.6"/>
  </joint>
  <link name="arm_link_3">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="0.55"/>
      <inertia ixx="2.950521e-03" ixy="0" ixz="0" iyy="2.950521e-03" iyz="0" izz="1.718750e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.25"/></geometry>
    </visual>
  </link>

  <!-- End-effector frame at the tip of the last link; z_E points out of the tool. -->
  <joint name="ee_joint" type="fixed">
    <parent link="arm_link_3"/>
    <child link="ee_link"/>
    <origin xyz="0 0 -0.25" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="ee_link"/>
</robot>

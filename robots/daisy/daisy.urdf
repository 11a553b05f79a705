<?xml version="1.0"?>
<!-- HEBI Daisy hexapod, written for gaitstudio from the public figures in
     robots/DAISY.md with primitive shapes only (no vendor meshes).
     Body frame: +x forward, +y left, +z up. Leg mounts at z = -0.10 m so that
     every shoulder (J2) axis lies in the body-origin plane z = 0.
     Joint zero: leg straight out, horizontal. J2/J3 positive = pitch down
     (rotation about the mount +y axis). Right legs have their J1 axis along -z,
     so equal joint angles give mirror-image poses. -->
<robot name="daisy">
  <material name="chassis"><color rgba="0.25 0.27 0.30 1"/></material>
  <material name="actuator"><color rgba="0.80 0.20 0.15 1"/></material>
  <material name="link"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="foot"><color rgba="0.10 0.10 0.10 1"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="5.4"/>
      <inertia ixx="0.04896" ixy="0" ixz="0" iyy="0.11538" iyz="0" izz="0.15858"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.5 0.32 0.08"/></geometry>
      <material name="chassis"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.5 0.32 0.08"/></geometry>
    </collision>
  </link>
  <link name="L1_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L1_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L1_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L1_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L1_hip"/>
    <origin xyz="0.2056810334 0.11875 -0.1" rpy="0 0 0.5235987756"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L1_J2_shoulder" type="revolute">
    <parent link="L1_hip"/>
    <child link="L1_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L1_J3_elbow" type="revolute">
    <parent link="L1_thigh"/>
    <child link="L1_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L1_foot_joint" type="fixed">
    <parent link="L1_shin"/>
    <child link="L1_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L2_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L2_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L2_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L2_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L2_hip"/>
    <origin xyz="0.2056810334 -0.11875 -0.1" rpy="0 0 -0.5235987756"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L2_J2_shoulder" type="revolute">
    <parent link="L2_hip"/>
    <child link="L2_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L2_J3_elbow" type="revolute">
    <parent link="L2_thigh"/>
    <child link="L2_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L2_foot_joint" type="fixed">
    <parent link="L2_shin"/>
    <child link="L2_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L3_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L3_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L3_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L3_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L3_hip"/>
    <origin xyz="0 0.1875 -0.1" rpy="0 0 1.570796327"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L3_J2_shoulder" type="revolute">
    <parent link="L3_hip"/>
    <child link="L3_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L3_J3_elbow" type="revolute">
    <parent link="L3_thigh"/>
    <child link="L3_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L3_foot_joint" type="fixed">
    <parent link="L3_shin"/>
    <child link="L3_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L4_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L4_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L4_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L4_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L4_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L4_hip"/>
    <origin xyz="0 -0.1875 -0.1" rpy="0 0 -1.570796327"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L4_J2_shoulder" type="revolute">
    <parent link="L4_hip"/>
    <child link="L4_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L4_J3_elbow" type="revolute">
    <parent link="L4_thigh"/>
    <child link="L4_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L4_foot_joint" type="fixed">
    <parent link="L4_shin"/>
    <child link="L4_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L5_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L5_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L5_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L5_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L5_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L5_hip"/>
    <origin xyz="-0.2056810334 0.11875 -0.1" rpy="0 0 2.617993878"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L5_J2_shoulder" type="revolute">
    <parent link="L5_hip"/>
    <child link="L5_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L5_J3_elbow" type="revolute">
    <parent link="L5_thigh"/>
    <child link="L5_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L5_foot_joint" type="fixed">
    <parent link="L5_shin"/>
    <child link="L5_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
  <link name="L6_hip">
    <inertial>
      <origin xyz="0 0 0.06125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00271" ixy="0" ixz="0" iyy="0.00271" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="L6_thigh">
    <inertial>
      <origin xyz="0.235625 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.009102083333" iyz="0" izz="0.009102083333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.245 0.04 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="actuator"/>
    </visual>
    <collision>
      <origin xyz="0.325 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="L6_shin">
    <inertial>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="5.1e-05" ixy="0" ixz="0" iyy="0.003018208333" iyz="0" izz="0.003018208333"/>
    </inertial>
    <visual>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
      <material name="link"/>
    </visual>
    <collision>
      <origin xyz="0.1625 0 0" rpy="0 0 0"/>
      <geometry><box size="0.265 0.03 0.03"/></geometry>
    </collision>
  </link>
  <link name="L6_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
    </collision>
  </link>
  <joint name="L6_J1_base" type="revolute">
    <parent link="base_link"/>
    <child link="L6_hip"/>
    <origin xyz="-0.2056810334 -0.11875 -0.1" rpy="0 0 -2.617993878"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L6_J2_shoulder" type="revolute">
    <parent link="L6_hip"/>
    <child link="L6_thigh"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.4" effort="40" velocity="1.6"/>
  </joint>
  <joint name="L6_J3_elbow" type="revolute">
    <parent link="L6_thigh"/>
    <child link="L6_shin"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.8" effort="20" velocity="3.1"/>
  </joint>
  <joint name="L6_foot_joint" type="fixed">
    <parent link="L6_shin"/>
    <child link="L6_foot"/>
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
  </joint>
</robot>

<?xml version="1.0"?>
<!--
  Hexapod with mammal-like sagittal legs (hexdyn's second leg design).

  Each leg, like a leg of Solo-12 or ANYmal:
    joint 1 (haa, hip abduction/adduction): about the body x axis, at the hip;
    joint 2 (hfe, hip flexion/extension):   about y, an abduction_offset outwards of the hip;
    joint 3 (kfe, knee flexion/extension):  about y, thigh_length below joint 2;
    foot frame: shank_length below joint 3 (the centre of the foot sphere is the contact point).
  At zero angles the leg hangs straight down. Positive hfe swings the thigh backwards, the knee
  bends with negative kfe only (the knee points backwards, as on Go1 and A1), so the leg has one
  inverse-kinematics branch within its limits. Right legs mirror the left ones: the abduction
  offset points to -y and the haa limits are mirrored (lower_right = -upper_left).

  This is not the 3R pattern of the paper's DH tables (joint axes along z), so hexdyn solves its
  inverse kinematics numerically (hexdyn.numeric_ik). Every quantity is an xacro argument; SI
  units, radians. Links are solid primitives (box trunk, cylinder hip, thigh and shank, sphere
  foot) whose inertias are computed from their mass and size about their centres of mass.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="hexapod_sagittal">

  <!-- trunk: mass (kg) and box size (m); its centre of mass is at its geometric centre -->
  <xacro:arg name="trunk_mass" default="2.4"/>
  <xacro:arg name="trunk_length" default="0.50"/>
  <xacro:arg name="trunk_width" default="0.14"/>
  <xacro:arg name="trunk_height" default="0.06"/>
  <!-- hip (haa joint) positions in the body frame, m (left legs at +y, right mirrored) -->
  <xacro:arg name="hip_front_x" default="0.21"/>
  <xacro:arg name="hip_middle_x" default="0.0"/>
  <xacro:arg name="hip_rear_x" default="-0.21"/>
  <xacro:arg name="hip_y" default="0.07"/>
  <xacro:arg name="hip_z" default="0.0"/>
  <!-- hip link: from the haa axis outwards to the hfe joint, a cylinder along y -->
  <xacro:arg name="abduction_offset" default="0.04"/>
  <xacro:arg name="hip_mass" default="0.10"/>
  <xacro:arg name="hip_radius" default="0.02"/>
  <!-- thigh and shank: cylinders along the leg, m and kg -->
  <xacro:arg name="thigh_length" default="0.13"/>
  <xacro:arg name="thigh_mass" default="0.12"/>
  <xacro:arg name="thigh_radius" default="0.012"/>
  <xacro:arg name="shank_length" default="0.13"/>
  <xacro:arg name="shank_mass" default="0.06"/>
  <xacro:arg name="shank_radius" default="0.008"/>
  <!-- foot: a solid sphere -->
  <xacro:arg name="foot_mass" default="0.01"/>
  <xacro:arg name="foot_radius" default="0.01"/>
  <!-- joint limits of the LEFT legs, rad; right legs mirror haa, share hfe and kfe -->
  <xacro:arg name="haa_lower" default="${radians(-30)}"/>
  <xacro:arg name="haa_upper" default="${radians(45)}"/>
  <xacro:arg name="hfe_lower" default="${radians(-70)}"/>
  <xacro:arg name="hfe_upper" default="${radians(150)}"/>
  <xacro:arg name="kfe_lower" default="${radians(-150)}"/>
  <xacro:arg name="kfe_upper" default="${radians(-5)}"/>
  <!-- actuator limits: torque (N m) and speed (rad/s) -->
  <xacro:arg name="haa_effort" default="4.0"/>
  <xacro:arg name="hfe_effort" default="4.0"/>
  <xacro:arg name="kfe_effort" default="4.0"/>
  <xacro:arg name="haa_velocity" default="8.0"/>
  <xacro:arg name="hfe_velocity" default="8.0"/>
  <xacro:arg name="kfe_velocity" default="8.0"/>

  <xacro:property name="offset" value="${float($(arg abduction_offset))}"/>
  <xacro:property name="thigh_length" value="${float($(arg thigh_length))}"/>
  <xacro:property name="shank_length" value="${float($(arg shank_length))}"/>

  <material name="trunk_orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="hip_blue"><color rgba="0.15 0.35 0.85 1.0"/></material>
  <material name="thigh_grey"><color rgba="0.30 0.30 0.35 1.0"/></material>
  <material name="shank_teal"><color rgba="0.10 0.65 0.60 1.0"/></material>
  <material name="foot_black"><color rgba="0.05 0.05 0.05 1.0"/></material>

  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="${$(arg trunk_mass)}"/>
      <inertia
        ixx="${$(arg trunk_mass) * ($(arg trunk_width)**2 + $(arg trunk_height)**2) / 12}"
        iyy="${$(arg trunk_mass) * ($(arg trunk_length)**2 + $(arg trunk_height)**2) / 12}"
        izz="${$(arg trunk_mass) * ($(arg trunk_length)**2 + $(arg trunk_width)**2) / 12}"
        ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="$(arg trunk_length) $(arg trunk_width) $(arg trunk_height)"/></geometry>
      <material name="trunk_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="$(arg trunk_length) $(arg trunk_width) $(arg trunk_height)"/></geometry>
    </collision>
  </link>

  <!-- a solid cylinder hanging along -z from its joint: inertia about its centre of mass -->
  <xacro:macro name="limb" params="name length mass radius material">
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${-length / 2}" rpy="0 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${mass * (3 * radius**2 + length**2) / 12}"
                 iyy="${mass * (3 * radius**2 + length**2) / 12}"
                 izz="${mass * radius**2 / 2}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <origin xyz="0 0 ${-length / 2}" rpy="0 0 0"/>
        <geometry><cylinder radius="${radius}" length="${length}"/></geometry>
        <material name="${material}"/>
      </visual>
    </link>
  </xacro:macro>

  <!-- one sagittal leg; side = 1 (left) or -1 (right) -->
  <xacro:macro name="leg" params="name side hip_x">
    <joint name="${name}_haa" type="revolute">
      <parent link="trunk"/>
      <child link="${name}_hip"/>
      <origin xyz="${hip_x} ${side * $(arg hip_y)} $(arg hip_z)" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit lower="${$(arg haa_lower) if side > 0 else -$(arg haa_upper)}"
             upper="${$(arg haa_upper) if side > 0 else -$(arg haa_lower)}"
             effort="$(arg haa_effort)" velocity="$(arg haa_velocity)"/>
    </joint>
    <link name="${name}_hip">
      <inertial>
        <origin xyz="0 ${side * offset / 2} 0" rpy="0 0 0"/>
        <mass value="$(arg hip_mass)"/>
        <inertia ixx="${$(arg hip_mass) * (3 * $(arg hip_radius)**2 + offset**2) / 12}"
                 iyy="${$(arg hip_mass) * $(arg hip_radius)**2 / 2}"
                 izz="${$(arg hip_mass) * (3 * $(arg hip_radius)**2 + offset**2) / 12}"
                 ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <origin xyz="0 ${side * offset / 2} 0" rpy="${pi/2} 0 0"/>
        <geometry><cylinder radius="$(arg hip_radius)" length="${offset}"/></geometry>
        <material name="hip_blue"/>
      </visual>
    </link>

    <joint name="${name}_hfe" type="revolute">
      <parent link="${name}_hip"/>
      <child link="${name}_thigh"/>
      <origin xyz="0 ${side * offset} 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="$(arg hfe_lower)" upper="$(arg hfe_upper)"
             effort="$(arg hfe_effort)" velocity="$(arg hfe_velocity)"/>
    </joint>
    <xacro:limb name="${name}_thigh" length="${thigh_length}" mass="$(arg thigh_mass)"
        radius="$(arg thigh_radius)" material="thigh_grey"/>

    <joint name="${name}_kfe" type="revolute">
      <parent link="${name}_thigh"/>
      <child link="${name}_shank"/>
      <origin xyz="0 0 ${-thigh_length}" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="$(arg kfe_lower)" upper="$(arg kfe_upper)"
             effort="$(arg kfe_effort)" velocity="$(arg kfe_velocity)"/>
    </joint>
    <xacro:limb name="${name}_shank" length="${shank_length}" mass="$(arg shank_mass)"
        radius="$(arg shank_radius)" material="shank_teal"/>

    <joint name="${name}_foot_joint" type="fixed">
      <parent link="${name}_shank"/>
      <child link="${name}_foot"/>
      <origin xyz="0 0 ${-shank_length}" rpy="0 0 0"/>
    </joint>
    <link name="${name}_foot">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="$(arg foot_mass)"/>
        <inertia ixx="${0.4 * $(arg foot_mass) * $(arg foot_radius)**2}"
                 iyy="${0.4 * $(arg foot_mass) * $(arg foot_radius)**2}"
                 izz="${0.4 * $(arg foot_mass) * $(arg foot_radius)**2}"
                 ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <geometry><sphere radius="$(arg foot_radius)"/></geometry>
        <material name="foot_black"/>
      </visual>
      <collision>
        <geometry><sphere radius="$(arg foot_radius)"/></geometry>
      </collision>
    </link>
  </xacro:macro>

  <!-- the paper's numbering: 1 front-left, 2 front-right, 3 middle-left, 4 middle-right,
       5 rear-left, 6 rear-right -->
  <xacro:leg name="front_left" side="1" hip_x="$(arg hip_front_x)"/>
  <xacro:leg name="front_right" side="-1" hip_x="$(arg hip_front_x)"/>
  <xacro:leg name="middle_left" side="1" hip_x="$(arg hip_middle_x)"/>
  <xacro:leg name="middle_right" side="-1" hip_x="$(arg hip_middle_x)"/>
  <xacro:leg name="rear_left" side="1" hip_x="$(arg hip_rear_x)"/>
  <xacro:leg name="rear_right" side="-1" hip_x="$(arg hip_rear_x)"/>
</robot>

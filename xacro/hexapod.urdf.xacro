<?xml version="1.0"?>
<!--
  Parametric 3R-leg hexapod (the default robot of hexdyn).

  Every quantity is an xacro argument with the paper's default (see docs/conventions.md and
  docs/paper-reproduction.md). SI units, radians. Render with "hexdyn urdf" with its set option,
  which validates the parameters first, or with plain `xacro hexapod.urdf.xacro name:=value`.

  Kinematics follow the Denavit-Hartenberg tables of the paper (Tables 1 and 2):
    leg frame {0}: at the hip, axes parallel to the body frame;
    joint 1 (coxa):  rotation about z0;           link 1 frame = Rz(theta1)
    joint 2 (femur): at Tx(L1) Rx(alpha1) of link 1, rotation about its z
    joint 3 (tibia): at Tx(L2) of link 2, rotation about its z
    foot frame {3}:  at Tx(L3) of link 3 (the DH frame {3}).
  alpha1 = +90 deg for left legs, -90 deg for right legs. A left leg at theta1 = 90 deg points its
  coxa along +y. Right-leg joint limits mirror the left ones (lower_right = -upper_left).
  Link inertias are about each link's centre of mass, with axes along the DH link frame.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="hexapod">

  <!-- link lengths, m (Table 5) -->
  <xacro:arg name="coxa_length" default="0.085"/>
  <xacro:arg name="femur_length" default="0.115"/>
  <xacro:arg name="tibia_length" default="0.100"/>
  <!-- link masses, kg (Table 5) -->
  <xacro:arg name="coxa_mass" default="0.152"/>
  <xacro:arg name="femur_mass" default="0.040"/>
  <xacro:arg name="tibia_mass" default="0.106"/>
  <!-- centre of mass of each link: fraction of its length from the proximal joint -->
  <xacro:arg name="coxa_com_ratio" default="0.5"/>
  <xacro:arg name="femur_com_ratio" default="0.5"/>
  <xacro:arg name="tibia_com_ratio" default="0.5"/>
  <!-- principal moments of inertia about the centre of mass, DH link axes, kg m^2 (Table 5) -->
  <xacro:arg name="coxa_ixx" default="1.00e-4"/>
  <xacro:arg name="coxa_iyy" default="8.28e-4"/>
  <xacro:arg name="coxa_izz" default="9.09e-4"/>
  <xacro:arg name="femur_ixx" default="0.23e-4"/>
  <xacro:arg name="femur_iyy" default="3.07e-4"/>
  <xacro:arg name="femur_izz" default="2.91e-4"/>
  <xacro:arg name="tibia_ixx" default="0.22e-4"/>
  <xacro:arg name="tibia_iyy" default="10.00e-4"/>
  <xacro:arg name="tibia_izz" default="10.01e-4"/>
  <!-- trunk: mass (kg) and box size (m); its centre of mass is at its geometric centre -->
  <xacro:arg name="trunk_mass" default="2.228"/>
  <xacro:arg name="trunk_length" default="0.50"/>
  <xacro:arg name="trunk_width" default="0.12"/>
  <xacro:arg name="trunk_height" default="0.05"/>
  <!-- hip positions in the body frame, m (left legs at +y, right legs mirrored at -y) -->
  <xacro:arg name="hip_front_x" default="0.2328"/>
  <xacro:arg name="hip_middle_x" default="0.0"/>
  <xacro:arg name="hip_rear_x" default="-0.2328"/>
  <xacro:arg name="hip_front_y" default="0.06"/>
  <xacro:arg name="hip_middle_y" default="0.06"/>
  <xacro:arg name="hip_rear_y" default="0.06"/>
  <xacro:arg name="hip_z" default="0.01"/>
  <!-- DH twist of link 1, rad (Tables 1 and 2) -->
  <xacro:arg name="left_coxa_twist" default="${pi/2}"/>
  <xacro:arg name="right_coxa_twist" default="${-pi/2}"/>
  <!-- joint limits of the LEFT legs, rad; right legs mirror them -->
  <xacro:arg name="coxa_lower" default="${radians(30)}"/>
  <xacro:arg name="coxa_upper" default="${radians(150)}"/>
  <xacro:arg name="femur_lower" default="${radians(-90)}"/>
  <xacro:arg name="femur_upper" default="${radians(90)}"/>
  <xacro:arg name="tibia_lower" default="${radians(-150)}"/>
  <xacro:arg name="tibia_upper" default="${radians(150)}"/>
  <!-- actuator limits: torque (N m) and speed (rad/s) -->
  <xacro:arg name="coxa_effort" default="4.0"/>
  <xacro:arg name="femur_effort" default="4.0"/>
  <xacro:arg name="tibia_effort" default="4.0"/>
  <xacro:arg name="coxa_velocity" default="6.0"/>
  <xacro:arg name="femur_velocity" default="6.0"/>
  <xacro:arg name="tibia_velocity" default="6.0"/>
  <!-- foot sphere radius, m (visual and collision; the contact point is the frame origin) -->
  <xacro:arg name="foot_radius" default="0.008"/>

  <xacro:property name="L1" value="${float($(arg coxa_length))}"/>
  <xacro:property name="L2" value="${float($(arg femur_length))}"/>
  <xacro:property name="L3" value="${float($(arg tibia_length))}"/>
  <xacro:property name="link_radius" value="0.008"/>

  <material name="trunk_orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="coxa_blue"><color rgba="0.15 0.35 0.85 1.0"/></material>
  <material name="femur_grey"><color rgba="0.30 0.30 0.35 1.0"/></material>
  <material name="tibia_teal"><color rgba="0.10 0.65 0.60 1.0"/></material>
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

  <!-- a link along its x axis: cylinder visual, inertia about the centre of mass in DH axes -->
  <xacro:macro name="leg_link" params="name length mass com_ratio ixx iyy izz dh_twist material">
    <link name="${name}">
      <inertial>
        <origin xyz="${com_ratio * length} 0 0" rpy="${dh_twist} 0 0"/>
        <mass value="${mass}"/>
        <inertia ixx="${ixx}" iyy="${iyy}" izz="${izz}" ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <origin xyz="${length / 2} 0 0" rpy="0 ${pi/2} 0"/>
        <geometry><cylinder radius="${link_radius}" length="${length}"/></geometry>
        <material name="${material}"/>
      </visual>
    </link>
  </xacro:macro>

  <!-- one 3R leg; side = 1 (left) or -1 (right) -->
  <xacro:macro name="leg" params="name side hip_x hip_y">
    <xacro:property name="twist"
        value="${$(arg left_coxa_twist) if side > 0 else $(arg right_coxa_twist)}"/>

    <joint name="${name}_coxa_joint" type="revolute">
      <parent link="trunk"/>
      <child link="${name}_coxa"/>
      <origin xyz="${hip_x} ${side * hip_y} $(arg hip_z)" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${$(arg coxa_lower) if side > 0 else -$(arg coxa_upper)}"
             upper="${$(arg coxa_upper) if side > 0 else -$(arg coxa_lower)}"
             effort="$(arg coxa_effort)" velocity="$(arg coxa_velocity)"/>
    </joint>
    <xacro:leg_link name="${name}_coxa" length="${L1}" mass="$(arg coxa_mass)"
        com_ratio="$(arg coxa_com_ratio)" ixx="$(arg coxa_ixx)" iyy="$(arg coxa_iyy)"
        izz="$(arg coxa_izz)" dh_twist="${twist}" material="coxa_blue"/>

    <joint name="${name}_femur_joint" type="revolute">
      <parent link="${name}_coxa"/>
      <child link="${name}_femur"/>
      <origin xyz="${L1} 0 0" rpy="${twist} 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${$(arg femur_lower) if side > 0 else -$(arg femur_upper)}"
             upper="${$(arg femur_upper) if side > 0 else -$(arg femur_lower)}"
             effort="$(arg femur_effort)" velocity="$(arg femur_velocity)"/>
    </joint>
    <xacro:leg_link name="${name}_femur" length="${L2}" mass="$(arg femur_mass)"
        com_ratio="$(arg femur_com_ratio)" ixx="$(arg femur_ixx)" iyy="$(arg femur_iyy)"
        izz="$(arg femur_izz)" dh_twist="0" material="femur_grey"/>

    <joint name="${name}_tibia_joint" type="revolute">
      <parent link="${name}_femur"/>
      <child link="${name}_tibia"/>
      <origin xyz="${L2} 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${$(arg tibia_lower) if side > 0 else -$(arg tibia_upper)}"
             upper="${$(arg tibia_upper) if side > 0 else -$(arg tibia_lower)}"
             effort="$(arg tibia_effort)" velocity="$(arg tibia_velocity)"/>
    </joint>
    <xacro:leg_link name="${name}_tibia" length="${L3}" mass="$(arg tibia_mass)"
        com_ratio="$(arg tibia_com_ratio)" ixx="$(arg tibia_ixx)" iyy="$(arg tibia_iyy)"
        izz="$(arg tibia_izz)" dh_twist="0" material="tibia_teal"/>

    <joint name="${name}_foot_joint" type="fixed">
      <parent link="${name}_tibia"/>
      <child link="${name}_foot"/>
      <origin xyz="${L3} 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${name}_foot">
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
  <xacro:leg name="front_left" side="1" hip_x="$(arg hip_front_x)" hip_y="$(arg hip_front_y)"/>
  <xacro:leg name="front_right" side="-1" hip_x="$(arg hip_front_x)" hip_y="$(arg hip_front_y)"/>
  <xacro:leg name="middle_left" side="1" hip_x="$(arg hip_middle_x)" hip_y="$(arg hip_middle_y)"/>
  <xacro:leg name="middle_right" side="-1" hip_x="$(arg hip_middle_x)" hip_y="$(arg hip_middle_y)"/>
  <xacro:leg name="rear_left" side="1" hip_x="$(arg hip_rear_x)" hip_y="$(arg hip_rear_y)"/>
  <xacro:leg name="rear_right" side="-1" hip_x="$(arg hip_rear_x)" hip_y="$(arg hip_rear_y)"/>
</robot>

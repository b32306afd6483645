<?xml version="1.0"?>
<!--
  Franka Emika Panda, 7 DoF, for ergsim.

  Kinematics: Franka's description (franka_ros/franka_description), link frames equal to
  Craig's modified Denavit-Hartenberg frames.
  Inertial parameters of links 1-7: identified by C. Gaz, M. Cognetti, A. Oliva,
  P. Robuffo Giordano and A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot
  With Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019
  (the same values as the panda.urdf of example-robot-data). Inertia tensors are about the
  centre of mass, in the link frame; SI units (kg, m, kg m^2).
  Hand and fingers: Franka's nominal values; the finger joints are fixed (fingers closed).

  Three placeholders, each a name in curly braces, are filled in at run time by
  ergsim.robot.description: mesh_dir (the installed pybullet_data/franka_panda/meshes/collision
  directory), hand (the hand and fingers, or nothing) and payload (the payload link attached at
  the flange, or nothing).
  Joint <limit> tags hold Franka's mechanical (hard) limits; the software limits the ERG
  enforces (the paper's) are in configs/panda.yaml.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.041018 -0.00014 0.049974"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link0.obj"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin rpy="0 0 0" xyz="0.003875 0.002081 -0.04762"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link1.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0.333"/>
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <axis xyz="0 0 1"/>
    <limit effort="87.0" lower="-2.9671" upper="2.9671" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.003141 -0.02872 0.003495"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link2.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <origin rpy="-1.5707963267948966 0 0" xyz="0 0 0"/>
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <axis xyz="0 0 1"/>
    <limit effort="87.0" lower="-1.8326" upper="1.8326" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin rpy="0 0 0" xyz="0.027518 0.039252 -0.066502"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link3.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0 -0.316 0"/>
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <axis xyz="0 0 1"/>
    <limit effort="87.0" lower="-2.9671" upper="2.9671" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.05317 0.104419 0.027454"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link4.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0.0825 0 0"/>
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <axis xyz="0 0 1"/>
    <limit effort="87.0" lower="-3.1416" upper="0.0" velocity="2.175"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.011953 0.041065 -0.038437"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link5.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <origin rpy="-1.5707963267948966 0 0" xyz="-0.0825 0.384 0"/>
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <axis xyz="0 0 1"/>
    <limit effort="12.0" lower="-2.9671" upper="2.9671" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin rpy="0 0 0" xyz="0.060149 -0.014117 -0.010517"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link6.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0 0 0"/>
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <axis xyz="0 0 1"/>
    <limit effort="12.0" lower="-0.0873" upper="3.8223" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin rpy="0 0 0" xyz="0.010517 -0.004252 0.061597"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <collision><geometry><mesh filename="{mesh_dir}/link7.obj"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0.088 0 0"/>
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <axis xyz="0 0 1"/>
    <limit effort="12.0" lower="-2.9671" upper="2.9671" velocity="2.61"/>
  </joint>
  <!-- The flange: the frame payloads and the hand are attached to. -->
  <link name="panda_link8">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="panda_joint8" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.107"/>
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
  </joint>
{hand}{payload}</robot>

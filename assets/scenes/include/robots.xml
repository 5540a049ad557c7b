<mujoco>
  <!-- Cop and robber: differential-drive bases of 0.34 m diameter (iRobot Create class) on planar
       joints (x, y, yaw). They move only through the velocity servos of include/actuators.xml:
       forward speed and yaw rate in the body frame, and a lateral servo held at zero that plays
       the part of the wheels' side grip (no sideways slip). Initial poses are set at reset. -->
  <body name="cop" pos="0 0 0">
    <joint name="cop_x" type="slide" axis="1 0 0" damping="0"/>
    <joint name="cop_y" type="slide" axis="0 1 0" damping="0"/>
    <joint name="cop_yaw" type="hinge" axis="0 0 1" damping="0"/>
    <geom name="cop_base" type="cylinder" size="0.17 0.05" pos="0 0 0.08" material="cop_body" mass="3.5"
          contype="1" conaffinity="1" friction="0.3 0.005 0.0001"/>
    <geom name="cop_mast" type="cylinder" size="0.04 0.12" pos="0.05 0 0.25" material="metal" mass="0.3"
          contype="0" conaffinity="0"/>
    <geom name="cop_wheel_left" type="cylinder" size="0.036 0.01" pos="0 0.13 0.036" euler="90 0 0" material="tyre"
          mass="0.1" contype="0" conaffinity="0"/>
    <geom name="cop_wheel_right" type="cylinder" size="0.036 0.01" pos="0 -0.13 0.036" euler="90 0 0" material="tyre"
          mass="0.1" contype="0" conaffinity="0"/>
    <site name="cop_drive" pos="0 0 0"/>
    <!-- Onboard camera: looks along the body's +x axis, tilted 8 degrees down; fovy 44.3 deg gives a
         57 deg horizontal field of view at 4:3. -->
    <camera name="cop_camera" pos="0.12 0 0.36" xyaxes="0 -1 0 0.1392 0 0.9903" fovy="44.3"/>
  </body>

  <body name="robber" pos="1 0 0">
    <joint name="robber_x" type="slide" axis="1 0 0" damping="0"/>
    <joint name="robber_y" type="slide" axis="0 1 0" damping="0"/>
    <joint name="robber_yaw" type="hinge" axis="0 0 1" damping="0"/>
    <geom name="robber_base" type="cylinder" size="0.17 0.05" pos="0 0 0.08" material="robber_body" mass="3.5"
          contype="1" conaffinity="1" friction="0.3 0.005 0.0001"/>
    <geom name="robber_tower" type="cylinder" size="0.12 0.18" pos="0 0 0.31" material="robber_body" mass="0.5"
          contype="0" conaffinity="0"/>
    <site name="robber_drive" pos="0 0 0"/>
  </body>
</mujoco>

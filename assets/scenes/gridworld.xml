<mujoco model="gridworld">
  <!-- The grid world of the value-of-information study (Lore et al. 2016, section 2 and figure 1):
       an open room of 18 x 15 cells of 0.5 m, a target robot that random-walks from cell to
       neighbouring cell, and six fixed cameras, each looking straight down on its own patch of cells
       (cameras 5 and 6 side by side). Units: metres; x east, y north; the grid starts at the
       south-west corner of map_bounds. This file is the one source of truth for the map, the patches
       (patch_* sites) and the cameras' detection and false-alarm rates. -->
  <compiler angle="degree"/>
  <option timestep="0.01" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <include file="include/materials.xml"/>

  <custom>
    <!-- The belief grid: rows, columns, cell size (m). -->
    <numeric name="belief_grid" data="15 18 0.5"/>
    <!-- Per camera (camera_1 .. camera_6): the probability that it reports the target when the
         target is in its patch, and that it reports one when it is not (figure 1 of the paper). -->
    <numeric name="camera_detection" data="0.99 0.99 0.99 0.99 0.99 0.99"/>
    <numeric name="camera_false_alarm" data="1e-4 0.1504 0.1585 0.1992 0.1510 0.1593"/>
  </custom>

  <worldbody>
    <light name="ceiling" pos="4.5 3.75 6" dir="0 0 -1" directional="true" castshadow="false" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <geom name="floor" type="plane" pos="4.5 3.75 0" size="5.2 4.45 0.1" material="floor" contype="0" conaffinity="0"/>
    <site name="map_bounds" class="region" pos="4.5 3.75 0" size="4.5 3.75 0.01"/>
    <site name="room_field" class="region" pos="4.5 3.75 0" size="4.5 3.75 0.01"/>

    <!-- Low walls round the field, just outside the grid. -->
    <geom name="outer_wall_south" class="wall" pos="4.5 -0.1 0.25" size="4.7 0.1 0.25"/>
    <geom name="outer_wall_north" class="wall" pos="4.5 7.6 0.25" size="4.7 0.1 0.25"/>
    <geom name="outer_wall_west" class="wall" pos="-0.1 3.75 0.25" size="0.1 3.75 0.25"/>
    <geom name="outer_wall_east" class="wall" pos="9.1 3.75 0.25" size="0.1 3.75 0.25"/>

    <!-- The cameras' patches, drawn faintly on the floor, and the cameras straight above them: an
         orthographic camera's fovy is the height of its view in metres, so a frame of the patch's
         aspect ratio shows exactly the patch. -->
    <site name="patch_1" type="box" pos="1.5 6 0.002" size="1 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <site name="patch_2" type="box" pos="4.5 6.5 0.002" size="1 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <site name="patch_3" type="box" pos="7.5 5.5 0.002" size="1 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <site name="patch_4" type="box" pos="1.75 1.5 0.002" size="1.25 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <site name="patch_5" type="box" pos="5.25 2 0.002" size="0.75 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <site name="patch_6" type="box" pos="6.75 2 0.002" size="0.75 1 0.001" rgba="0.25 0.55 0.95 0.18"/>
    <camera name="camera_1" pos="1.5 6 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="camera_2" pos="4.5 6.5 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="camera_3" pos="7.5 5.5 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="camera_4" pos="1.75 1.5 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="camera_5" pos="5.25 2 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="camera_6" pos="6.75 2 3" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2"/>
    <camera name="overhead" pos="4.5 3.75 12" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="8.1"/>

    <!-- The target: the robber's body on planar joints, moved by world-frame velocity servos
         (an omnidirectional base); its pose is set only at reset. -->
    <body name="target" pos="0 0 0">
      <joint name="target_x" type="slide" axis="1 0 0" damping="0"/>
      <joint name="target_y" type="slide" axis="0 1 0" damping="0"/>
      <geom name="target_base" type="cylinder" size="0.17 0.05" pos="0 0 0.08" material="robber_body" mass="3.5"
            contype="1" conaffinity="1" friction="0.3 0.005 0.0001"/>
      <geom name="target_tower" type="cylinder" size="0.12 0.18" pos="0 0 0.31" material="robber_body" mass="0.5"
            contype="0" conaffinity="0"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="target_vx" joint="target_x" kv="150" ctrlrange="-1.2 1.2"/>
    <velocity name="target_vy" joint="target_y" kv="150" ctrlrange="-1.2 1.2"/>
  </actuator>
</mujoco>

<mujoco model="fleming">
  <!-- The Fleming building space of the value-of-information search study. Units: metres.
       World frame: x east, y north, z up; the origin lies in the hallway.
       This file is the one source of truth for the map: rooms are the room_* sites,
       landmarks the landmark_* geoms, walls the wall_* and outer_wall_* geoms. -->
  <compiler angle="degree"/>
  <option timestep="0.01" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="1280" offheight="720"/>
    <!-- Clip planes are relative to the model extent (about 21 m here): keep the near plane at
         about 4 cm, so a robber right in front of the cop camera is still drawn. -->
    <map znear="0.002" zfar="5"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>

  <include file="include/materials.xml"/>

  <custom>
    <!-- The belief grid of the paper over this map: rows, columns, cell size (m), cells from the
         south-west corner of map_bounds. -->
    <numeric name="belief_grid" data="72 136 0.1"/>
    <!-- The testbed's cop start: the hallway origin, facing north (x, y, yaw in degrees). -->
    <numeric name="cop_start" data="0 0 90"/>
    <!-- The prior over the robber's position, and where the robber starts: a Gaussian mixture, one
         component per room; per component weight, mean x, mean y, variance x, variance y (m^2). -->
    <numeric name="prior_mixture" data="32 -5.5 2.0 5.0 2.0   14 2.0 2.0 1.0 2.0   15 -4.0 -0.5 7.5 0.5
                                        14 -9.0 -2.5 2.0 1.0  14 -4.0 -2.5 2.0 1.0  14 1.5 -2.5 2.0 1.0"/>
    <!-- The questions the cop may ask, in the order schedulers and learned models index them:
         'near' a landmark geom, 'inside' a room site. -->
    <text name="questions" data="near landmark_bookcase; near landmark_desk; near landmark_chair;
                                 near landmark_filing_cabinet; near landmark_dining_table;
                                 near landmark_mars_poster; near landmark_cassini_poster; near landmark_fridge;
                                 near landmark_checkers_table; near landmark_fern;
                                 inside room_study; inside room_library; inside room_kitchen;
                                 inside room_billiard_room; inside room_hallway; inside room_dining_room"/>
    <!-- The testbed's 68 questions (--questions testbed): each landmark near, behind, in front of,
         left of, right of (front_* sites give each landmark's front; left and right are the
         landmark's own, facing out of its front), each room inside, near, outside. -->
    <text name="questions_testbed" data="near landmark_bookcase; behind landmark_bookcase; in front of landmark_bookcase; left of landmark_bookcase; right of landmark_bookcase;
                                         near landmark_desk; behind landmark_desk; in front of landmark_desk; left of landmark_desk; right of landmark_desk;
                                         near landmark_chair; behind landmark_chair; in front of landmark_chair; left of landmark_chair; right of landmark_chair;
                                         near landmark_filing_cabinet; behind landmark_filing_cabinet; in front of landmark_filing_cabinet; left of landmark_filing_cabinet; right of landmark_filing_cabinet;
                                         near landmark_dining_table; behind landmark_dining_table; in front of landmark_dining_table; left of landmark_dining_table; right of landmark_dining_table;
                                         near landmark_mars_poster; behind landmark_mars_poster; in front of landmark_mars_poster; left of landmark_mars_poster; right of landmark_mars_poster;
                                         near landmark_cassini_poster; behind landmark_cassini_poster; in front of landmark_cassini_poster; left of landmark_cassini_poster; right of landmark_cassini_poster;
                                         near landmark_fridge; behind landmark_fridge; in front of landmark_fridge; left of landmark_fridge; right of landmark_fridge;
                                         near landmark_checkers_table; behind landmark_checkers_table; in front of landmark_checkers_table; left of landmark_checkers_table; right of landmark_checkers_table;
                                         near landmark_fern; behind landmark_fern; in front of landmark_fern; left of landmark_fern; right of landmark_fern;
                                         inside room_study; near room_study; outside room_study;
                                         inside room_library; near room_library; outside room_library;
                                         inside room_kitchen; near room_kitchen; outside room_kitchen;
                                         inside room_billiard_room; near room_billiard_room; outside room_billiard_room;
                                         inside room_hallway; near room_hallway; outside room_hallway;
                                         inside room_dining_room; near room_dining_room; outside room_dining_room"/>
  </custom>

  <worldbody>
    <light name="ceiling_west" pos="-6 0 4" dir="0.3 0.2 -1" directional="true" castshadow="false" diffuse="0.3 0.3 0.3" specular="0 0 0"/>
    <light name="ceiling_east" pos="1 0 4" dir="0.2 0.1 -1" directional="true" castshadow="false" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
    <geom name="floor" type="plane" pos="-2.75 0.175 0" size="7.2 3.8 0.1" material="floor" contype="0" conaffinity="0"/>

    <!-- Interior walls: 18 segments of 1.15 m, 0.1524 m thick, 1 m high. -->
    <geom name="wall_00" class="wall" pos="-7.0000 -2.7000 0.5" size="0.0762 0.5750 0.5"/>
    <geom name="wall_01" class="wall" pos="-7.0000 -1.5500 0.5" size="0.0762 0.5750 0.5"/>
    <geom name="wall_02" class="wall" pos="-6.3490 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_03" class="wall" pos="-5.1990 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_04" class="wall" pos="-4.0490 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_05" class="wall" pos="-2.0000 -1.5500 0.5" size="0.0762 0.5750 0.5"/>
    <geom name="wall_06" class="wall" pos="-1.3490 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_07" class="wall" pos="-0.1990 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_08" class="wall" pos="0.9510 -1.0000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_09" class="wall" pos="-6.7990 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_10" class="wall" pos="-5.6490 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_11" class="wall" pos="-4.4990 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_12" class="wall" pos="-3.3490 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_13" class="wall" pos="-2.1990 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_14" class="wall" pos="0.6510 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_15" class="wall" pos="1.8010 1.4000 0.5" size="0.5750 0.0762 0.5"/>
    <geom name="wall_16" class="wall" pos="0.0000 1.9750 0.5" size="0.0762 0.5750 0.5"/>
    <geom name="wall_17" class="wall" pos="0.0000 3.1250 0.5" size="0.0762 0.5750 0.5"/>
    <!-- Outer walls: inner faces on the map bounds. -->
    <geom name="outer_wall_north" class="wall" pos="-2.7500 3.7562 0.5" size="6.9024 0.0762 0.5"/>
    <geom name="outer_wall_south" class="wall" pos="-2.7500 -3.4062 0.5" size="6.9024 0.0762 0.5"/>
    <geom name="outer_wall_west" class="wall" pos="-9.5762 0.1750 0.5" size="0.0762 3.5050 0.5"/>
    <geom name="outer_wall_east" class="wall" pos="4.0762 0.1750 0.5" size="0.0762 3.5050 0.5"/>
    <!-- Map bounds and rooms (axis-aligned rectangles). -->
    <site name="map_bounds" class="region" pos="-2.7500 0.1750 0.001" size="6.7500 3.5050 0.001"/>
    <site name="room_study" class="region" pos="-4.5000 -2.1650 0.001" size="2.5000 1.1650 0.001"/>
    <site name="room_library" class="region" pos="1.0000 -2.1650 0.001" size="3.0000 1.1650 0.001"/>
    <site name="room_kitchen" class="region" pos="-4.7500 2.5400 0.001" size="4.7500 1.1400 0.001"/>
    <site name="room_billiard_room" class="region" pos="2.0000 2.5400 0.001" size="2.0000 1.1400 0.001"/>
    <site name="room_hallway" class="region" pos="-2.7500 0.2000 0.001" size="6.7500 1.2000 0.001"/>
    <site name="room_dining_room" class="region" pos="-8.2500 -2.1650 0.001" size="1.2500 1.1650 0.001"/>
    <!-- Landmarks: footprint boxes, rotation counter-clockwise about the centre. -->
    <geom name="landmark_bookcase" class="landmark" material="wood_dark" pos="0.0 -1.2 0.900" size="0.090 0.190 0.900" euler="0 0 270"/>
    <geom name="landmark_desk" class="landmark" material="wood" pos="-5.5 -2.0 0.375" size="0.305 0.495 0.375" euler="0 0 0"/>
    <geom name="landmark_chair" class="landmark" material="wood_dark" pos="3.0 -2.0 0.450" size="0.230 0.205 0.450" euler="0 0 270"/>
    <geom name="landmark_filing_cabinet" class="landmark" material="metal" pos="-4.0 -1.32 0.500" size="0.250 0.185 0.500" euler="0 0 270"/>
    <geom name="landmark_dining_table" class="landmark" material="wood" pos="-8.24 -2.15 0.375" size="0.585 0.345 0.375" euler="0 0 270"/>
    <geom name="landmark_mars_poster" class="landmark" material="poster_mars" pos="-4.38 3.67 0.600" size="0.025 0.420 0.300" euler="0 0 270"/>
    <geom name="landmark_cassini_poster" class="landmark" material="poster_cassini" pos="1.38 3.67 0.600" size="0.025 0.280 0.300" euler="0 0 270"/>
    <geom name="landmark_fridge" class="landmark" material="appliance" pos="-9.1 3.3 0.900" size="0.230 0.230 0.900" euler="0 0 315"/>
    <geom name="landmark_checkers_table" class="landmark" material="felt" pos="2.04 2.66 0.375" size="0.250 0.250 0.375" euler="0 0 270"/>
    <geom name="landmark_fern" class="landmark" material="plant" pos="-2.475 1.06 0.500" size="0.250 0.250 0.500" euler="0 0 270"/>
    <!-- Each landmark's front: the midpoint of its front face (the behind / in front of / left of /
         right of questions); a front_* site must lie on a face of its landmark's footprint. -->
    <site name="front_bookcase" class="region" pos="0.0000 -1.2900 0.001" size="0.02 0.02 0.001"/>
    <site name="front_desk" class="region" pos="-5.1950 -2.0000 0.001" size="0.02 0.02 0.001"/>
    <site name="front_chair" class="region" pos="3.0000 -2.2300 0.001" size="0.02 0.02 0.001"/>
    <site name="front_filing_cabinet" class="region" pos="-4.0000 -1.5700 0.001" size="0.02 0.02 0.001"/>
    <site name="front_dining_table" class="region" pos="-8.2400 -2.7350 0.001" size="0.02 0.02 0.001"/>
    <site name="front_mars_poster" class="region" pos="-4.3800 3.6450 0.001" size="0.02 0.02 0.001"/>
    <site name="front_cassini_poster" class="region" pos="1.3800 3.6450 0.001" size="0.02 0.02 0.001"/>
    <site name="front_fridge" class="region" pos="-8.9374 3.1374 0.001" size="0.02 0.02 0.001"/>
    <site name="front_checkers_table" class="region" pos="2.0400 2.4100 0.001" size="0.02 0.02 0.001"/>
    <site name="front_fern" class="region" pos="-2.4750 0.8100 0.001" size="0.02 0.02 0.001"/>
    <!-- One security camera per room, high in a corner; one orthographic overhead camera. -->
    <camera name="security_study" pos="-6.8 -1.2 2.4" xyaxes="-0.3869 -0.9221 0.0000 0.6394 -0.2683 0.7206" fovy="75"/>
    <camera name="security_library" pos="3.8 -1.2 2.4" xyaxes="-0.3258 0.9454 0.0000 -0.5952 -0.2051 0.7769" fovy="75"/>
    <camera name="security_kitchen" pos="-0.2 3.5 2.4" xyaxes="-0.2064 0.9785 0.0000 -0.4487 -0.0947 0.8886" fovy="75"/>
    <camera name="security_billiard_room" pos="3.8 3.5 2.4" xyaxes="-0.4706 0.8824 0.0000 -0.6723 -0.3586 0.6476" fovy="75"/>
    <camera name="security_hallway" pos="3.8 0.2 2.4" xyaxes="-0.0000 1.0000 0.0000 -0.3440 -0.0000 0.9390" fovy="75"/>
    <camera name="security_dining_room" pos="-9.3 -1.2 2.4" xyaxes="-0.6767 -0.7363 0.0000 0.6330 -0.5817 0.5108" fovy="75"/>
    <camera name="overhead" pos="-2.7500 0.1750 12" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="7.4"/>

    <include file="include/robots.xml"/>
  </worldbody>

  <include file="include/actuators.xml"/>
</mujoco>

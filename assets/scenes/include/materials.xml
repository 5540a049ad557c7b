<mujoco>
  <!-- Shared look of the Fleming-style indoor scenes. No material is magenta: that colour is the robber's. -->
  <asset>
    <texture name="floor_tiles" type="2d" builtin="checker" rgb1="0.62 0.62 0.60" rgb2="0.55 0.55 0.53" width="256" height="256"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.87 0.90" rgb2="0.55 0.58 0.62" width="64" height="64"/>
    <material name="floor" texture="floor_tiles" texrepeat="27 14" reflectance="0"/>
    <material name="wall" rgba="0.86 0.82 0.72 1"/>
    <material name="wood" rgba="0.55 0.38 0.20 1"/>
    <material name="wood_dark" rgba="0.36 0.24 0.13 1"/>
    <material name="metal" rgba="0.45 0.47 0.50 1"/>
    <material name="appliance" rgba="0.92 0.93 0.94 1"/>
    <material name="felt" rgba="0.10 0.42 0.22 1"/>
    <material name="plant" rgba="0.20 0.55 0.15 1"/>
    <material name="poster_mars" rgba="0.85 0.45 0.15 1"/>
    <material name="poster_cassini" rgba="0.15 0.30 0.70 1"/>
    <material name="cop_body" rgba="0.15 0.25 0.60 1"/>
    <material name="robber_body" rgba="0.95 0.05 0.85 1"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
  </asset>

  <default>
    <default class="wall">
      <geom type="box" material="wall" contype="1" conaffinity="1" group="0"/>
    </default>
    <default class="landmark">
      <geom type="box" contype="1" conaffinity="1" group="0"/>
    </default>
    <default class="region">
      <!-- Named regions of the map: never collide, hidden from every render (site group 5). -->
      <site type="box" rgba="0 0 0 0" group="5"/>
    </default>
  </default>
</mujoco>

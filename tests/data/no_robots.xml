<mujoco model="no_robots">
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <site name="map_bounds" type="box" pos="0 0 0" size="1 1 0.001"/>
    <site name="room_only" type="box" pos="0 0 0" size="1 1 0.001"/>
  </worldbody>
</mujoco>

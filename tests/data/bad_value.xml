<mujoco model="bad_value">
  <worldbody>
    <geom name="floor" type="sphere" size="oops"/>
  </worldbody>
</mujoco>

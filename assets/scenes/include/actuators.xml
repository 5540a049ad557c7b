<mujoco>
  <!-- Body-frame velocity servos of the two robots (site transmission: the gear is in the site frame). -->
  <actuator>
    <velocity name="cop_forward" site="cop_drive" gear="1 0 0 0 0 0" kv="150" ctrlrange="-0.5 0.5"/>
    <velocity name="cop_lateral" site="cop_drive" gear="0 1 0 0 0 0" kv="150" ctrlrange="-0.01 0.01"/>
    <velocity name="cop_turn" site="cop_drive" gear="0 0 0 0 0 1" kv="5" ctrlrange="-2 2"/>
    <velocity name="robber_forward" site="robber_drive" gear="1 0 0 0 0 0" kv="150" ctrlrange="-0.3 0.3"/>
    <velocity name="robber_lateral" site="robber_drive" gear="0 1 0 0 0 0" kv="150" ctrlrange="-0.01 0.01"/>
    <velocity name="robber_turn" site="robber_drive" gear="0 0 0 0 0 1" kv="5" ctrlrange="-2 2"/>
  </actuator>
</mujoco>

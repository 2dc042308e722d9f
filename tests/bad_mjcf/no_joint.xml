<?xml version="1.0"?>
<!-- expect: no moving joint below 'base' -->
<mujoco><worldbody><body name="base"><body name="l1"><geom size="0.05" mass="1"/></body></body></worldbody></mujoco>

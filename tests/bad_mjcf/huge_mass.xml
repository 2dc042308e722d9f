<?xml version="1.0"?>
<!-- expect: body 'l1' mass:  -->
<mujoco><worldbody><body name="base"><body name="l1"><joint axis="0 0 1"/><geom size="0.05" mass="1e300"/></body></body></worldbody></mujoco>

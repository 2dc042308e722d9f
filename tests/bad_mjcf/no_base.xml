<?xml version="1.0"?>
<!-- expect: no body 'base' -->
<mujoco><worldbody><body name="l1" pos="0 0 0.1"><joint name="j1" axis="0 0 1"/><geom size="0.05" mass="1"/><body name="l2" pos="0 0 0.3"><joint name="j2" axis="0 1 0"/><geom size="0.05" mass="1"/></body></body></worldbody></mujoco>

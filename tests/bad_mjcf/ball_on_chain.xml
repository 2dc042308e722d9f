<?xml version="1.0"?>
<!-- expect: body 'l1': 1 joint(s) (ball); a chain body needs exactly one hinge or slide joint -->
<mujoco><worldbody><body name="base"><body name="l1"><joint type="ball"/><geom size="0.05" mass="1"/><body name="l2" pos="0 0 0.3"><joint name="j2" axis="0 1 0"/><geom size="0.05" mass="1"/></body></body></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: body 'l1': 2 joint(s) (hinge, hinge); a chain body needs exactly one hinge or slide joint -->
<mujoco><worldbody><body name="base"><body name="l1"><joint name="a" axis="1 0 0"/><joint name="b" axis="0 1 0"/><geom size="0.05" mass="1"/></body></body></worldbody></mujoco>

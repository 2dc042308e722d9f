<?xml version="1.0"?>
<!-- expect: <mesh name='z'> file '/dev/zero': /dev/zero is outside the model's folder -->
<mujoco><asset><mesh name="z" file="/dev/zero"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom type="mesh" mesh="z"/></body></body></worldbody></mujoco>

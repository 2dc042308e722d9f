<?xml version="1.0"?>
<!-- expect: <mesh name='m'> file 'zero' (meshdir '/dev'): /dev/zero is outside the model's folder -->
<mujoco><compiler meshdir="/dev"/><asset><mesh name="m" file="zero"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom type="mesh" mesh="m"/></body></body></worldbody></mujoco>

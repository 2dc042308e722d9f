<?xml version="1.0"?>
<!-- expect: <mesh> file '/dev/zero': outside the model's folder -->
<mujoco><asset><mesh name="m" file="/dev/zero"/></asset><worldbody><body name="base"/></worldbody></mujoco>

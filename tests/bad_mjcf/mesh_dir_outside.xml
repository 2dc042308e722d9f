<?xml version="1.0"?>
<!-- expect: <mesh> file 'zero': outside the model's folder -->
<mujoco><compiler meshdir="/dev"/><asset><mesh name="m" file="zero"/></asset><worldbody><body name="base"/></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: MuJoCo:  -->
<mujoco><worldbody><body name="base"><joint type="hinge" nosuchattribute="1"/></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: <include> file '../bad_urdf/malformed.urdf': outside the model's folder -->
<mujoco><include file="../bad_urdf/malformed.urdf"/><worldbody><body name="base"/></worldbody></mujoco>

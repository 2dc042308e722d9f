<?xml version="1.0"?>
<!-- expect: malformed XML -->
<mujoco><worldbody><body name="base"></worldbody></mujoco>

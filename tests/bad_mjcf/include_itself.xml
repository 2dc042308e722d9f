<?xml version="1.0"?>
<!-- expect: includes itself (cycle) -->
<mujoco><include file="include_itself.xml"/><worldbody><body name="base"/></worldbody></mujoco>

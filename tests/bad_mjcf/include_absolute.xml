<?xml version="1.0"?>
<!-- expect: <include> file '/etc/passwd': outside the model's folder -->
<mujoco><include file="/etc/passwd"/><worldbody><body name="base"/></worldbody></mujoco>

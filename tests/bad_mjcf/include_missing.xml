<?xml version="1.0"?>
<!-- expect: <include> file 'no_such_file.xml': cannot read file -->
<mujoco><include file="no_such_file.xml"/><worldbody><body name="base"/></worldbody></mujoco>

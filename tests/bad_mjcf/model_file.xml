<?xml version="1.0"?>
<!-- expect: <model> file='x.xml': files named by <model> are not supported -->
<mujoco><asset><model name="m" file="x.xml"/></asset><worldbody><body name="base"/></worldbody></mujoco>

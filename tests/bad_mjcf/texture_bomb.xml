<?xml version="1.0"?>
<!-- expect: <texture> width='5000' height='5000': more than -->
<mujoco><asset><texture name="t" type="2d" builtin="checker" width="5000" height="5000"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>

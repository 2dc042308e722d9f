<?xml version="1.0"?>
<!-- expect: <hfield> nrow='5000' ncol='5000': more than -->
<mujoco><asset><hfield name="h" nrow="5000" ncol="5000" size="1 1 1 1"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: <flexcomp> count='200 200 1': more than 10000 points -->
<mujoco><worldbody><flexcomp name="f" type="grid" count="200 200 1" spacing="0.01 0.01 0.01" radius="0.001" dim="2"/><body name="base"><body name="l1"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: <mesh builtin='cone'> params='8000 1': about 1.6e+04 vertices -->
<mujoco><asset><mesh name="m" builtin="cone" params="8000 1"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom type="mesh" mesh="m"/></body></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: and body 'l1' takes its inertia from it -->
<mujoco><compiler inertiafromgeom="true"/><asset><mesh file="../../../../../../../../etc/passwd"/></asset><worldbody><body name="base"><body name="l1"><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><geom type="mesh" mesh="passwd"/></body></body></worldbody></mujoco>

<?xml version="1.0"?>
<!-- expect: MuJoCo: Error: mass and inertia of moving bodies must be larger than mjMINVAL Element name 'l1' -->
<mujoco><worldbody><body name="base"><body name="l1"><joint axis="0 0 1"/></body></body></worldbody></mujoco>

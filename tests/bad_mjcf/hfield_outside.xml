<?xml version="1.0"?>
<!-- expect: <hfield> file '/etc/hostname': /etc/hostname is outside the model's folder -->
<mujoco><asset><hfield name="h" file="/etc/hostname" size="1 1 1 1"/></asset><worldbody><body name="base"><body name="l1"><joint/><geom type="sphere" size="0.1"/></body></body></worldbody></mujoco>

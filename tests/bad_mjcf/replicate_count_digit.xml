<?xml version="1.0"?>
<!-- expect: <replicate> count='²': expected a whole number of copies -->
<mujoco><worldbody><body name="base"><replicate count="²" offset="0 0 0.1"><body name="r"><geom size="0.01"/></body></replicate><body name="l1"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>

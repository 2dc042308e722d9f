<?xml version="1.0"?>
<!-- expect: <replicate> count='900': more than 1000 copies (refused) -->
<mujoco><worldbody><body name="base"><replicate count="900" offset="0 0 0.1"><body name="a"><geom size="0.01"/></body></replicate><replicate count="900" offset="0.1 0 0"><body name="b"><geom size="0.01"/></body></replicate><body name="l1"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>

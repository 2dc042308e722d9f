<?xml version="1.0"?>
<!-- expect: <replicate> count='1000': more than 1000 copies (refused) -->
<mujoco><worldbody><body name="base"><replicate count="1000" offset="0 0 0.1"><replicate count="1000" offset="0.1 0 0"><body><joint/><geom size="0.01"/></body></replicate></replicate></body></worldbody></mujoco>

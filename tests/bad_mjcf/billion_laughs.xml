<?xml version="1.0"?>
<!-- expect: refused:  -->
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;">]>
<mujoco><worldbody><body name="base">&lol2;</body></worldbody></mujoco>

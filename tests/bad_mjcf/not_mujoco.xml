<?xml version="1.0"?>
<!-- expect: <mujocoinclude>: expected a <mujoco> root element -->
<mujocoinclude><worldbody/></mujocoinclude>

<?xml version="1.0"?>
<!-- A robot without the wheel joints that config/drive.yaml names (right_wheel_joint,
     left_wheel_joint), for startup_bad_urdf.test. -->
<robot name="no_wheels">
  <link name="base_link"/>
</robot>

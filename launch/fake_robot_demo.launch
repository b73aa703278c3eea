<launch>
  <!-- A full example the way a TurtleBot-style robot starts: the robot's drivers (here the test
       suite's simulated robot publishing /map, /odom, /scan and tf, and taking /cmd_vel), then
       move_base from ferrobase with the stock parameter files. -->
  <node pkg="ferrobase" type="fake_robot.py" name="fake_robot" output="screen"/>
  <include file="$(find ferrobase)/launch/move_base.launch"/>
</launch>

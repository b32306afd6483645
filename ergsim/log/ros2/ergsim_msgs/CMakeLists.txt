# ergsim_msgs: the ERG's messages of ergsim's ROS 2 bags. Build it in a colcon workspace
# (`colcon build --packages-select ergsim_msgs`) to play a bag's /ergsim topics with `ros2 bag play`;
# tools that read the definitions from the bag (Foxglove, PlotJuggler, rosbags) need no build.
cmake_minimum_required(VERSION 3.8)
project(ergsim_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ErgState.msg"
  "msg/Clearance.msg"
  DEPENDENCIES std_msgs
)

ament_package()

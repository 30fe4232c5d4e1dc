cmake_minimum_required(VERSION 3.8)
project(lfd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DemoSegment.msg"
  "msg/RegistrationCost.msg"
  "msg/RegistrationParams.msg"
  "msg/TpsTransform.msg"
  "srv/DeleteDemo.srv"
  "srv/FindNearestDemo.srv"
  "srv/GetDemo.srv"
  "srv/GetRopeCloud.srv"
  "srv/ListDemos.srv"
  "srv/PlanFollowTrajectory.srv"
  "srv/RecordDemo.srv"
  "srv/RegisterClouds.srv"
  "srv/SimGetRope.srv"
  "srv/SimJudgeKnot.srv"
  "srv/SimPerturb.srv"
  "srv/SimReset.srv"
  "srv/SimStep.srv"
  "srv/TransferTrajectory.srv"
  "action/ExecuteTask.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs trajectory_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

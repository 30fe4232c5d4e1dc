# Parameters of pcd_publisher (lfd_ros): publish a PCD file as sensor_msgs/PointCloud2.
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
pcd_publisher:
  ros__parameters:
    # restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and
    # simulated launches
    loopback_only: false
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0
    domain_id: -1
    # request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds
    # peers), basic
    service_mapping: enhanced
    # log level of this node: error, warn, info, debug or trace
    log_level: info
    # PCD file to publish (required)
    file: ""
    # output topic
    topic: cloud
    # frame of the points (the cloud's header.frame_id)
    frame_id: base_footprint
    # publications per second; 0 = once, latched (transient local)
    rate: 0.0

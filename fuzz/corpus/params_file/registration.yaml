# Parameters of the registration node (lfd_registration's registration_node).
# Run: registration_node --ros-args --params-file config/registration.yaml
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
registration:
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
    # publish the last registration as a MarkerArray on ~/markers
    publish_markers: true
    # print the resolved parameters as one JSON line on stdout at start
    print_parameters: false
    # largest cloud a request may send, in points after its voxel grid (params.voxel); larger
    # ones are refused at once (time grows as n^3, memory as n^2: 2,000 points take about 10 s
    # and 0.3 GB)
    max_points: 2000
    # most poses one TransferTrajectory request may send, all trajectories together
    max_poses: 10000
    # requests worked on at once, off the thread that takes requests (more wait in order of
    # arrival, up to 64 per worker; beyond that the reply is busy)
    max_concurrent: 2

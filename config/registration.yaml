# Parameters of the registration node (lfd_registration's registration_node).
# Run: registration_node --ros-args --params-file config/registration.yaml
registration:
  ros__parameters:
    # Restrict DDS to 127.0.0.1. On in tests and simulated launches; off beside a real robot.
    loopback_only: false
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment (or 0).
    domain_id: -1
    # Service request/reply mapping: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds), basic.
    service_mapping: enhanced
    # error, warn, info, debug, trace
    log_level: info
    # Publish the last registration (source, target, warped source, warped grid) on ~/markers.
    publish_markers: true
    # Print the resolved parameters as one JSON line at start.
    print_parameters: false

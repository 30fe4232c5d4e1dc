# Parameters of pcd_publisher (lfd_ros): publish a PCD file as sensor_msgs/PointCloud2.
pcd_publisher:
  ros__parameters:
    loopback_only: false
    domain_id: -1
    service_mapping: enhanced
    log_level: info
    # PCD file to publish (required).
    file: ""
    # Topic (relative names resolve in the node's namespace; ~/ for private).
    topic: cloud
    frame_id: base_footprint
    # Publications per second; 0 = once, latched (transient local).
    rate: 0.0

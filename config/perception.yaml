# Parameters of the perception node (perception_node --help-params lists them all).
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
perception:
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
    # camera cloud (sensor_msgs/PointCloud2 XYZRGB, organized or not), subscribed with sensor-data
    # QoS
    input_topic: /head_mount_kinect/depth_registered/points
    # frame of the output cloud and of the workspace box (looked up through TF)
    base_frame: base_footprint
    # rope colour: red, white, or custom (then hue_min .. val_max are used)
    colour_preset: red
    # custom colour: lowest hue, degrees (above hue_max: the range wraps through 0)
    hue_min: 340.0
    # custom colour: highest hue, degrees
    hue_max: 20.0
    # custom colour: lowest saturation (0 to 1)
    sat_min: 0.45
    # custom colour: highest saturation (0 to 1)
    sat_max: 1.0
    # custom colour: lowest value (brightness, 0 to 1)
    val_min: 0.25
    # custom colour: highest value (brightness, 0 to 1)
    val_max: 1.0
    # lower corner [x, y, z] of the workspace box (the table top) in base_frame, metres
    workspace_min: [0.2, -0.8, 0.5]
    # upper corner [x, y, z] of the workspace box in base_frame, metres
    workspace_max: [1.3, 0.8, 1.2]
    # voxel-grid edge, metres (0 = off)
    voxel: 0.015
    # isolated-point filter radius, metres (0 = off)
    outlier_radius: 0.025
    # neighbours a point needs within outlier_radius
    outlier_min_neighbors: 2
    # points closer than this are one cluster, metres
    cluster_tolerance: 0.04
    # clusters with fewer points are dropped
    min_cluster_points: 4
    # keep only the largest this-many clusters (0 = all)
    max_clusters: 0
    # ~/get_rope_cloud: how long to wait for a fresh frame when the request says 0, seconds
    wait_timeout: 2.0

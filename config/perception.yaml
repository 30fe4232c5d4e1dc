# Parameters of the perception node (perception_node --help-params lists them all).
perception:
  ros__parameters:
    input_topic: /head_mount_kinect/depth_registered/points
    base_frame: base_footprint
    # red | white | custom (custom uses hue_min .. val_max)
    colour_preset: red
    # The table-top workspace in base_frame, metres.
    workspace_min: [0.2, -0.8, 0.5]
    workspace_max: [1.3, 0.8, 1.2]
    voxel: 0.015
    outlier_radius: 0.025
    outlier_min_neighbors: 2
    cluster_tolerance: 0.04
    min_cluster_points: 4
    max_clusters: 0
    wait_timeout: 2.0

# Parameters of the placelab node (placelab-ros-node --help describes each).
# placelab-ros-node --ros-args --params-file placelab.yaml -p model:=/path/to/model.skops
placelab:
  ros__parameters:
    # path of a model file written by `placelab train` ('': the ready model for the first scan's beam layout, as `placelab classify` without --model)
    model: ""
    # sensor_msgs/LaserScan input (sensor-data QoS)
    scan_topic: "scan"
    # std_msgs/String output: the class of each scan
    label_topic: "place/label"
    # std_msgs/Float32MultiArray output: the K class probabilities of each scan
    posterior_topic: "place/posterior"
    # m; also publish each scan's fixed-lag posterior, conditioned on the next lag metres of its run (0: none)
    lag: 0.0
    # std_msgs/String output (with lag > 0): the class of each scan after the lag
    lagged_label_topic: "place/label_lagged"
    # std_msgs/Float32MultiArray output (with lag > 0): each scan's posterior after the lag
    lagged_posterior_topic: "place/posterior_lagged"
    # 'standardise': align each scan's features onto the model's training statistics with running statistics of the scans seen so far (label-free; 'none': off)
    align: "none"
    # comma-separated classes of the model to classify with, e.g. corridor,room,doorway for a building without halls: the others are conditioned away at every scan, the filter included, as `placelab classify --classes` ('': every class)
    classes: ""
    # s; a longer pause between two scans starts a new run of the filter
    reset_gap: 2.0
    # nav_msgs/Odometry input: the metres driven between scans ('': none)
    odom_topic: "odom"
    # s; a scan stamped up to this much after the newest pose takes that pose
    pose_hold: 0.2
    # geometry_msgs/PoseWithCovarianceStamped input: the robot in the map frame for the live semantic map ('' or silent: the odometry poses)
    map_pose_topic: "amcl_pose"
    # nav_msgs/OccupancyGrid per class: <map_topic>/<class>
    map_topic: "place/map"
    # Hz the live semantic map is published at (0: no map)
    map_rate: 1.0
    # m; cell side of the live semantic map
    map_resolution: 0.1
    # m; cells this close to the robot get each scan's posterior
    map_radius: 0.5
    # kernel centres per SVM of a reduced-set approximation (faster; posteriors then differ from placelab classify; 0: exact)
    svm_budget: 0
    # Hz of the diagnostic_msgs/DiagnosticArray on /diagnostics
    diagnostics_rate: 1.0

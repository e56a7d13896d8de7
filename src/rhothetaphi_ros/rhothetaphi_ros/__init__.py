"""ROS 2 glue both nodes share: parameter schema and rclpy declarations, parameter files, the
run loop and scheduling, the service client, the answer tag, ROS domains and child processes."""

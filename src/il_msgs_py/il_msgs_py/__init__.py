"""The il message contract. Submodules: field, contract, messages (ROS-free); qos, markers (need ROS)."""

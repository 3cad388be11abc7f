"""The ROS 2 layer: the node, its parameters and message conversions. The only
package (with :mod:`..tools`) that imports rclpy and message packages."""

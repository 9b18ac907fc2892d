"""The topic contract between simulator and controller, and the shared vehicle record.

ROS-free modules: errors, units, vehicle, paths. ``contract`` and ``conversions``
import the message packages (not rclpy's executor) so that nodes stay thin.
"""

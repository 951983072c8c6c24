"""The ROS edge every node process shares: node base class, spin and signals, stamps, diagnostics,
the localhost-only DDS environment and the build of the ``scour_msgs`` interfaces.

Only node modules, the launcher and the bag recorder/replayer import it (it imports rclpy).
"""

"""ROS 2 through rosbridge: the ``ros2`` device, the protocol client, message conversions, and
the simulated robot served behind the same protocol (``neurosim robot-sim``). See docs/ros2.md."""
from neurosim.devices.ros2.device import Ros2Robot  # noqa: F401  (registers the device type)

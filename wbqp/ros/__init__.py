"""ROS 2 nodes: wbqp's controller for a real robot (``wbqp ros controller``) and the simulator as a node
(``wbqp ros sim``), docs/ros.md.

The ROS-free parts (parameters, the controller's input checks, its tick and the run-file recorder) live in
:mod:`wbqp.ros.params`, :mod:`wbqp.ros.inputs` and :mod:`wbqp.ros.core` and import without rclpy; only
:mod:`wbqp.ros.nodes` and :mod:`wbqp.ros.msgs` need the extra ``wbqp[ros]`` (ROS 2 Kilted wheels from PyPI).
"""

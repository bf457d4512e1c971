"""The ROS 2 adapters of rotor_sim: the only place that imports rclpy or message packages.

Each ``*_node`` module is a thin :class:`~rotor_sim.nodes.base.RotorSimNode`:
declare parameters, build the core's configuration, create interfaces,
convert messages to and from core objects.  :mod:`.entry` holds the console
entry points (which install :mod:`rotor_sim.stop`, the signal handling every
process shares) and :mod:`.rig` starts the whole rig from one's shell.
"""

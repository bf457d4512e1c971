"""rotor_sim: a virtual rotor rig (Jeffcott rotor on short journal bearings).

The core modules (params, cases, model, simulation, output, ...) import no
rclpy; the ``*_node`` modules adapt them to ROS 2.  Importing this package has
no side effects.
"""

__version__ = "0.2.0"

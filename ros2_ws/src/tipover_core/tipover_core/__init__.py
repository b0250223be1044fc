"""tipover_core: the ROS-free model of a hydraulic log-loader on a compliant base.

Modules (import what you need; nothing heavy is imported here):

* :mod:`tipover_core.model` — :class:`~tipover_core.model.LogLoaderModel`, the paper's M, C, G,
  suspension, edge heights and forward dynamics;
* :mod:`tipover_core.simulate` — scenarios through the fast or the reference integrator;
* :mod:`tipover_core.hydraulics` — valves, cylinder pressures, joint torques;
* :mod:`tipover_core.stability` — static moment, ZMP, Force–Angle and energy margins;
* :mod:`tipover_core.alerts` — alert levels with hysteresis;
* :mod:`tipover_core.frames` — the single reference for axes, signs and units.

No module here imports rclpy (a test checks it).
"""

__version__ = "0.1.0"

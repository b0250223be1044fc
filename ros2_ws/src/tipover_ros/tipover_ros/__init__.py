"""ROS 2 adapters shared by the tipover nodes.

* :mod:`tipover_ros.convert` — tipover_core values to and from standard messages;
* :mod:`tipover_ros.qos` — the QoS profile of every topic;
* :mod:`tipover_ros.node_support` — vetted read-only parameters, valve subscriptions, ``main``;
* :mod:`tipover_ros.subscriber_gate` — hold a node's start until its audience has subscribed;
* :mod:`tipover_ros.running_clock` — a node clock that counts on while it stands still;
* :mod:`tipover_ros.diagnostics` — ``/diagnostics`` in diagnostic_updater's conventions.

The project's own messages are built in the packages that publish them (``tipover_sim``,
``tipover_predictor``); this package sits below ``tipover_msgs_sim``.
"""

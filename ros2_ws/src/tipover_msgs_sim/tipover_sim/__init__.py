"""The simulator side of tipover: the simulator node, the scenario player and their messages.

The model they run is ``tipover_core``; the adapters they share with the predictor are
``tipover_ros``.
"""

"""The graph runners: the node classes of :mod:`oedipus_ros.nodes` composed in one process.

:mod:`.mission` runs a scenario through the whole graph in one executor (``oedipus-mission``,
``oedipus-reproduce``, the tests); :mod:`.sweep_runner` is the sweep's ``runner: graph`` (one bag
per case). This package imports nothing itself, so that registering the sweep runner (or parsing
``oedipus-mission``'s options) loads no rclpy.
"""

#: the rclpy executors a mission can spin its nodes with (``oedipus-mission --executor``)
EXECUTORS = ("events", "single", "multi")

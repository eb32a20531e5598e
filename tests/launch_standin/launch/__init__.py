"""Stand-in of ``launch`` (tests only): the LaunchDescription and LaunchContext a launch file sees."""


class LaunchDescription:
    def __init__(self, initial_entities=None):
        self.entities = list(initial_entities or [])


class LaunchContext:
    """``launch_configurations``: the launch arguments' values (str), as ``launch`` keeps them."""

    def __init__(self, launch_configurations=None):
        self.launch_configurations = dict(launch_configurations or {})

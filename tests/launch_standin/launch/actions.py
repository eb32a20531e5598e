"""Stand-in of ``launch.actions`` (tests only): the actions record their arguments."""


class DeclareLaunchArgument:
    def __init__(self, name, *, default_value=None, description=None, choices=None):
        self.name, self.default_value, self.description, self.choices = name, default_value, description, choices


class GroupAction:
    def __init__(self, actions, *, scoped=True, forwarding=True, launch_configurations=None):
        self.actions, self.scoped = list(actions), scoped


class OpaqueFunction:
    def __init__(self, *, function, args=None, kwargs=None):
        self.function, self.args, self.kwargs = function, list(args or []), dict(kwargs or {})

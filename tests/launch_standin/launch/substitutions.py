"""Stand-in of ``launch.substitutions`` (tests only)."""


class LaunchConfiguration:
    def __init__(self, variable_name, *, default=None):
        self.variable_name, self.default = variable_name, default

    def perform(self, context):
        value = context.launch_configurations.get(self.variable_name, self.default)
        if value is None:  # launch raises SubstitutionFailure for an undeclared argument
            raise LookupError(f"launch configuration {self.variable_name!r} does not exist")
        return value

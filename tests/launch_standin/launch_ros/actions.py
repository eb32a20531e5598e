"""Stand-in of ``launch_ros.actions`` (tests only): Node and PushRosNamespace record their arguments."""


class Node:
    def __init__(self, *, executable, package=None, name=None, namespace=None, exec_name=None, parameters=None,
                 remappings=None, ros_arguments=None, arguments=None, **kwargs):
        self.executable, self.package, self.name, self.namespace = executable, package, name, namespace
        self.parameters, self.remappings = list(parameters or []), list(remappings or [])
        self.ros_arguments, self.arguments, self.kwargs = list(ros_arguments or []), list(arguments or []), kwargs


class PushRosNamespace:
    def __init__(self, namespace):
        self.namespace = namespace

"""Build stub: all metadata is in pyproject.toml; colcon's ament_python build needs this file.

``ros2 run oedipus_ros <exe>`` runs ``<prefix>/lib/oedipus_ros/<exe>``. What stays here, each for
one reason (tests/test_packaging.py covers every one):

1. :class:`install_data` -- pip puts console scripts only in ``<prefix>/bin``: add a ``/bin/sh``
   launcher ``lib/oedipus_ros/<exe>`` per script (skipped under colcon, whose setup.cfg already
   installs the scripts there).
2. ``_Distribution.has_data`` -- setuptools' editable_wheel looks up ``has_data`` (distutils names
   it ``has_data_files``): without the alias ``pip install -e .`` drops the ament index and share/.
3. ``_Distribution.parse_config_files`` -- colcon-python-setup-py ``literal_eval``s the
   distribution's repr and fails on the ``SpecifierSet`` of ``requires-python``
   (colcon/colcon-python-setup-py#56): keep it a string.
4. :func:`_link_project_files_for_colcon_symlink_install` -- ``colcon build --symlink-install``
   runs from a build directory without pyproject.toml (all the metadata) or README.md: link them.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import setuptools  # noqa: F401  (imported first: provides the distutils below)
from distutils.command.install_data import install_data as _install_data  # noqa: E402
from setuptools import setup  # noqa: E402
from setuptools.dist import Distribution  # noqa: E402

PACKAGE = "oedipus_ros"
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")

LAUNCHER = """\
#!/bin/sh
# ament-layout launcher for the oedipus_ros executable '{name}' (written by setup.py at install).
# `ros2 run oedipus_ros {name}` executes <prefix>/lib/oedipus_ros/{name}; the console script that
# pip generated (with the interpreter of this environment in its shebang) is <prefix>/bin/{name}.
self=$(readlink -f -- "$0" 2>/dev/null) || self=$0
prefix=$(CDPATH= cd -- "$(dirname -- "$self")/../.." && pwd) || exit 127
if [ ! -x "$prefix/bin/{name}" ]; then
    echo "oedipus_ros: $prefix/bin/{name} not found; reinstall the package with pip" >&2
    exit 127
fi
exec "$prefix/bin/{name}" "$@"
"""


def console_script_names(dist) -> list[str]:  # noqa: ANN001
    """Names of the distribution's console scripts ([project.scripts] in pyproject.toml)."""
    eps = dist.entry_points or {}
    spec = eps.get("console_scripts", []) if isinstance(eps, dict) else []
    if isinstance(spec, str):
        spec = spec.splitlines()
    elif isinstance(spec, dict):
        spec = [f"{k} = {v}" for k, v in spec.items()]
    names = []
    for line in spec:
        name = line.split("=", 1)[0].strip()
        if name:
            if not _SAFE_NAME.match(name):
                raise ValueError(f"console script name {name!r} is not usable as a file name")
            names.append(name)
    return sorted(set(names))


class install_data(_install_data):  # noqa: N801 - distutils command name
    """install_data plus the ``lib/oedipus_ros/<exe>`` launchers when the scripts go elsewhere."""

    def run(self) -> None:
        super().run()
        lib_dir = os.path.join(self.install_dir, "lib", PACKAGE)
        scripts_dir = self.get_finalized_command("install").install_scripts
        if os.path.normpath(os.path.abspath(scripts_dir)) == os.path.normpath(os.path.abspath(lib_dir)):
            return  # colcon / setup.cfg: the console scripts themselves are installed there
        self.mkpath(lib_dir)
        for name in console_script_names(self.distribution):
            path = os.path.join(lib_dir, name)
            if not self.dry_run:
                with open(path, "w", encoding="utf-8", newline="\n") as f:
                    f.write(LAUNCHER.format(name=name))
                os.chmod(path, 0o755)
            self.outfiles.append(path)


class _Distribution(Distribution):
    """Two workarounds, both harmless where they are not needed.

    * setuptools' editable_wheel installs data files only if ``dist.has_data()`` exists (it looks
      up ``has_<category>``, distutils calls it ``has_data_files``), so ``pip install -e .`` would
      leave out the ament layout: provide the alias.
    * colcon-python-setup-py reads the configured distribution back with ``ast.literal_eval`` of
      its repr, which fails on the ``SpecifierSet`` that setuptools makes of pyproject's
      ``requires-python`` (colcon/colcon-python-setup-py#56): keep it a string, as a setup.py
      argument would be.
    """

    def has_data(self) -> bool:
        return self.has_data_files()

    def parse_config_files(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003
        super().parse_config_files(*args, **kwargs)
        for obj in (self, self.metadata):
            value = getattr(obj, "python_requires", None)
            if value is not None and not isinstance(value, str):
                obj.python_requires = str(value)


def _link_project_files_for_colcon_symlink_install() -> None:
    """``colcon build --symlink-install`` runs ``setup.py develop`` from a symlink to this file in
    its build directory, where it links the packages, setup.cfg and the data files but not
    pyproject.toml (all the metadata) nor the README it names: link those in as well."""
    here = Path(__file__).resolve().parent
    cwd = Path.cwd()
    if cwd.resolve() == here or not Path(__file__).is_symlink():
        return
    for name in ("pyproject.toml", "README.md"):
        if not (cwd / name).exists() and (here / name).exists():
            (cwd / name).symlink_to(here / name)


_link_project_files_for_colcon_symlink_install()
setup(cmdclass={"install_data": install_data}, distclass=_Distribution)

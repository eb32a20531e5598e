"""Structure of the scenario schema: modules by role, no private imports, a section is one file."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

from oedipus_ros.scenario import SECTIONS, Scenario
from oedipus_ros.scenario.sections import __path__ as SECTIONS_PATH

REPO = Path(__file__).resolve().parents[2]
PKG = REPO / "oedipus_ros"


def _imports_of_private_names(path: Path) -> list[str]:
    bad = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module != "__future__":
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    bad.append(f"{path.relative_to(REPO)}:{node.lineno}: from {node.module} import {alias.name}")
    return bad


def test_scenario_and_sweep_modules_import_no_private_names():
    files = sorted((PKG / "scenario").rglob("*.py")) + sorted((PKG / "sweep").glob("*.py"))
    bad = [b for f in files for b in _imports_of_private_names(f)]
    assert not bad, "\n".join(bad)


def test_every_section_module_is_registered_in_order():
    modules = sorted(p.stem for p in Path(SECTIONS_PATH[0]).glob("*.py") if not p.name.startswith("_"))
    assert sorted(cls.__module__.rsplit(".", 1)[1] for cls in SECTIONS.values()) == modules
    orders = [cls.ORDER for cls in SECTIONS.values()]
    assert orders == sorted(orders) and len(set(orders)) == len(orders)
    assert [f.name for f in Scenario.__dataclass_fields__.values()] == [*SECTIONS, "source"]


def test_a_new_section_is_one_file(tmp_path):
    """Copy the package, add one file to scenario/sections/, and the new keys work everywhere."""
    shutil.copytree(PKG, tmp_path / "oedipus_ros", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "oedipus_ros" / "scenario" / "sections" / "winch.py").write_text(textwrap.dedent('''
        """The ``winch.*`` section (a test fixture)."""
        from dataclasses import dataclass
        from typing import ClassVar

        from ...errors import ScenarioError
        from ..keys import Section, key


        @dataclass(frozen=True, kw_only=True)
        class WinchConfig(Section):
            """``winch.*``: a deployment winch.

            brake_torque: N m, [0, 10], default 0.5.
            """

            SECTION: ClassVar[str] = "winch"
            ORDER: ClassVar[int] = 75
            brake_torque: float = key(0.5, "float", "brake torque", unit="N m", lo=0.0, hi=10.0)

            def check_scenario(self, scenario) -> None:
                if self.brake_torque > scenario.tether.tension:
                    raise ScenarioError("exceeds tether.tension", key="winch.brake_torque")
    '''))
    probe = textwrap.dedent("""
        import oedipus_ros, sys
        from oedipus_ros.scenario import SECTIONS, ScenarioError, describe_keys, loads_scenario
        assert oedipus_ros.__file__.startswith(sys.argv[1]), oedipus_ros.__file__
        assert list(SECTIONS).index("winch") == list(SECTIONS).index("tether") + 1
        s = loads_scenario("winch: {brake_torque: 0.25}\\n", {"tether.tension": "2"})
        assert s.winch.brake_torque == 0.25 and s.to_flat()["winch.brake_torque"] == 0.25
        assert "winch.brake_torque" in [r.key for r in describe_keys()]
        for text, needle in (("winch: {brake_torque: 11}", "winch.brake_torque: 11 is out of range"),
                             ("winch: {brake_toque: 1}", "did you mean 'winch.brake_torque'"),
                             ("winch: {brake_torque: 1.5}", "winch.brake_torque: exceeds tether.tension")):
            try:
                loads_scenario(text)
            except ScenarioError as exc:
                assert needle in str(exc), str(exc)
            else:
                raise AssertionError(text)
        print("ok")
    """)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    r = subprocess.run([sys.executable, "-c", probe, str(tmp_path)], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr

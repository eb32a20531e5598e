"""The layering rules, checked on the whole module graph drawn from the source (``ast``, no imports run).

Every import counts: top level, inside functions and under ``if TYPE_CHECKING:``.

* **Floors.** Every module of the package sits on one floor of :data:`FLOORS` (bottom first; the
  docs/DEVELOPING.md's Layout section lists the same); an import may point to its own floor or below, never up.
* **No cycles.** The module graph has no strongly connected component (two or more modules that
  reach each other), nor has the graph of the top-level units (``oedipus_ros.coupled``,
  ``oedipus_ros.cdr``, ...).
* **ROS** (rclpy, rosidl, rmw, message packages) is imported only by the shell: ``ros/``,
  ``nodes/``, ``graph/`` and the two commands that spin nodes themselves, ``cli/mission.py`` and
  ``cli/replay.py``.
* **Neutral modules** (``graph_names``, ``errors``, ``cdr``) import nothing of the package but
  each other.
* **Function-local imports** carry a comment (on their line or the line above) saying why they are
  not at the top: an optional extra, or a measured start-up saving.

What an import is an edge to (:func:`edges_of`): ``import a.b`` and ``from a.b import name`` point
to ``a.b``; ``from a import b`` points to ``a.b`` when ``a.b`` is a module, else to ``a`` (the name
is one the package's ``__init__`` defines or re-exports). The implicit import of a package's
``__init__`` that Python performs before any of its submodules is not an edge: a submodule doing
``from . import sibling`` depends on the sibling, not on the ``__init__``. A submodule that takes a
*re-exported name* from its own package (``from . import load_scenario``) does depend on the
``__init__``, which imports that submodule: a cycle, and reported as one.

The rules are tested against synthetic modules as well, so they cannot pass by finding nothing.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "oedipus_ros"
PKG = "oedipus_ros"
SHELL = ("oedipus_ros.ros", "oedipus_ros.nodes", "oedipus_ros.graph")
ROS_CLIS = ("oedipus_ros.cli.mission", "oedipus_ros.cli.replay")
NEUTRAL = {"oedipus_ros.graph_names": set(), "oedipus_ros.errors": {"oedipus_ros.graph_names"},
           "oedipus_ros.cdr": set()}
ROS_TOP = {"rclpy", "rosidl_runtime_py", "rosidl_parser", "rosidl_adapter", "rmw", "rmw_implementation",
           "rosbag2_py", "ament_index_python", "launch", "launch_ros", "builtin_interfaces", "rosgraph_msgs",
           "rcl_interfaces", "type_description_interfaces", "unique_identifier_msgs"}

#: The floors, bottom first: a module may import its own floor and those below. A module belongs to
#: the floor of the longest prefix that names it (``oedipus_ros`` alone: the package's ``__init__``).
FLOORS: tuple[tuple[str, ...], ...] = (
    ("oedipus_ros", "oedipus_ros.graph_names", "oedipus_ros.errors"),  # names, exit codes, the errors
    ("oedipus_ros.yamlload", "oedipus_ros.cdr", "oedipus_ros.ros_env"),  # utilities
    ("oedipus_ros.stepping",),  # the one stepper and the numba helpers
    ("oedipus_ros.tether", "oedipus_ros.coning", "oedipus_ros.magnetometer"),  # no payload dynamics needed
    ("oedipus_ros.dynamics",),
    ("oedipus_ros.coupled",),
    ("oedipus_ros.scenario",),
    ("oedipus_ros.bag",),
    ("oedipus_ros.analysis",),
    ("oedipus_ros.viz",),
    ("oedipus_ros.fit",),
    ("oedipus_ros.sweep",),
    ("oedipus_ros.reconstruct",),  # the joint flight study, run through the sweep package
    ("oedipus_ros.ros",),
    ("oedipus_ros.nodes",),
    ("oedipus_ros.graph",),  # the graph runners, composing node classes
    ("oedipus_ros.reports",),
    ("oedipus_ros.cli",),
)


@functools.lru_cache(maxsize=None)
def _parse(source: str) -> ast.Module:
    """``ast.parse``, once per source text (each rule test walks the whole package again)."""
    return ast.parse(source)


def _is_ros(mod: str) -> bool:
    top = mod.split(".")[0]
    return top in ROS_TOP or top.startswith("rosidl_") or top.endswith(("_msgs", "_srvs", "_interfaces"))


def _within(mod: str, prefixes: tuple[str, ...] | str) -> bool:
    prefixes = (prefixes,) if isinstance(prefixes, str) else prefixes
    return any(mod == p or mod.startswith(p + ".") for p in prefixes)


def module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _base(name: str, is_package: bool, level: int, module: str | None) -> str:
    """The absolute module a relative ``from`` names."""
    base = name.split(".") if is_package else name.split(".")[:-1]
    stem = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join(stem + ([module] if module else []))


@functools.lru_cache(maxsize=None)
def _statements(name: str, source: str, is_package: bool) -> tuple[tuple[str | None, tuple[str, ...]], ...]:
    """Every import of ``source`` as (absolute module of a ``from``, or None for ``import``; names)."""
    out = []
    for node in ast.walk(_parse(source)):
        if isinstance(node, ast.Import):
            out.append((None, tuple(a.name for a in node.names)))
        elif isinstance(node, ast.ImportFrom):
            mod = _base(name, is_package, node.level, node.module) if node.level else (node.module or "")
            out.append((mod, tuple(a.name for a in node.names)))
    return tuple(out)


def imports_of(name: str, source: str, *, is_package: bool = False) -> set[str]:
    """Absolute names of everything ``source`` (module ``name``) may import: each module, and for
    ``from a import b`` also ``a.b`` (``b`` may be a module)."""
    out: set[str] = set()
    for mod, names in _statements(name, source, is_package):
        if mod is None:
            out.update(names)
        else:
            out.add(mod)
            out.update(f"{mod}.{n}" for n in names if n != "*")
    return {m for m in out if m}


def _local_imports(tree: ast.AST) -> list[ast.stmt]:
    """The import statements inside function bodies."""
    found: dict[int, ast.stmt] = {}
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    found[id(node)] = node
    return list(found.values())


def _local_import_groups(tree: ast.AST) -> list[list[ast.stmt]]:
    """The function-local imports in runs of consecutive import statements (one block, one reason)."""
    local = {id(n) for n in _local_imports(tree)}
    groups: list[list[ast.stmt]] = []
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            stmts = getattr(node, field, None)
            if not isinstance(stmts, list):  # a lambda's or an expression's body
                continue
            run: list[ast.stmt] = []
            for stmt in stmts:
                if id(stmt) in local:
                    run.append(stmt)
                    continue
                if run:
                    groups.append(run)
                run = []
            if run:
                groups.append(run)
    return groups


def edges_of(name: str, source: str, modules: set[str], *, is_package: bool = False) -> set[str]:
    """The package modules ``source`` (module ``name``) depends on (the rule in the module docstring)."""
    out: set[str] = set()
    for mod, names in _statements(name, source, is_package):
        if mod is None:
            out.update(names)
            continue
        subs = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in modules]
        out.update(subs)
        if len(subs) < len(names):
            out.add(mod)
    return {m for m in out if _within(m, PKG) and m != name}


def floor_of(name: str) -> int | None:
    best: tuple[int, int] | None = None  # (prefix length, floor)
    for level, prefixes in enumerate(FLOORS):
        for p in prefixes:
            # the bare package name is its __init__ only, not every module under it
            if (name == p if p == PKG else _within(name, p)) and (best is None or len(p) > best[0]):
                best = (len(p), level)
    return None if best is None else best[1]


def unit_of(name: str) -> str:
    """The top-level unit of a module: ``oedipus_ros.coupled.kernel`` -> ``oedipus_ros.coupled``."""
    return ".".join(name.split(".")[:2])


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of two or more nodes (Tarjan, iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    x = stack.pop()
                    on_stack.discard(x)
                    comp.append(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def module_graph(modules: dict[str, tuple[str, bool]]) -> dict[str, set[str]]:
    names = set(modules)
    return {name: {e for e in edges_of(name, src, names, is_package=is_pkg) if e in names}
            for name, (src, is_pkg) in modules.items()}


def violations(modules: dict[str, tuple[str, bool]]) -> list[str]:
    """Rule breaks in ``modules``: name -> (source, is_package)."""
    bad = []
    graph = module_graph(modules)
    for name, (src, is_pkg) in sorted(modules.items()):
        floor = floor_of(name)
        if floor is None:
            bad.append(f"{name} is on no floor (add it to FLOORS and to docs/DEVELOPING.md's Layout)")
        for imp in sorted(graph[name]):
            there = floor_of(imp)
            if floor is not None and there is not None and there > floor:
                bad.append(f"{name} (floor {floor}) imports upward: {imp} (floor {there})")
        for imp in sorted(imports_of(name, src, is_package=is_pkg)):
            pkg_imp = _within(imp, PKG)
            if _is_ros(imp) and not (_within(name, SHELL) or name in ROS_CLIS):
                bad.append(f"{name} imports ROS ({imp}) outside the shell")
            if name in NEUTRAL and pkg_imp and imp != PKG and not any(_within(imp, ok) for ok in NEUTRAL[name]):
                bad.append(f"{name} is neutral but imports {imp}")
    for comp in strongly_connected(graph):
        bad.append("import cycle among modules: " + " <-> ".join(comp))
    units: dict[str, set[str]] = {}
    for name, targets in graph.items():
        units.setdefault(unit_of(name), set()).update(unit_of(t) for t in targets if unit_of(t) != unit_of(name))
    for comp in strongly_connected(units):
        bad.append("import cycle among subpackages: " + " <-> ".join(comp))
    return bad


def unexplained_local_imports(modules: dict[str, tuple[str, bool]]) -> list[str]:
    """The function-local imports of ``modules`` without a comment saying why: a block of consecutive
    imports is explained by a comment on the line above it or on any of its lines."""
    bad = []
    for name, (src, _is_pkg) in sorted(modules.items()):
        lines = src.splitlines()
        for group in _local_import_groups(_parse(src)):
            first, last = group[0].lineno, group[-1].end_lineno or group[-1].lineno
            above = lines[first - 2].strip() if first > 1 else ""
            if not above.startswith("#") and not any("#" in line for line in lines[first - 1:last]):
                bad.append(f"{name}:{first} imports inside a function without a comment saying why")
    return bad


def package_modules(root: Path = ROOT) -> dict[str, tuple[str, bool]]:
    return {module_name(p, root): (p.read_text(encoding="utf-8"), p.name == "__init__.py")
            for p in sorted(root.rglob("*.py"))}


def test_the_package_keeps_its_layers():
    mods = package_modules()
    assert len(mods) > 50 and "oedipus_ros.graph.mission" in mods and "oedipus_ros.graph_names" in mods
    assert violations(mods) == []


def test_every_floor_names_something_that_exists():
    mods = package_modules()
    missing = [p for floor in FLOORS for p in floor if not any(_within(m, p) for m in mods)]
    assert missing == []


def test_the_import_parser_sees_relative_function_level_and_type_checking_imports():
    src = ("from __future__ import annotations\nfrom typing import TYPE_CHECKING\nfrom ..ros import topics\n"
           "from . import profile\nif TYPE_CHECKING:\n    from rclpy.node import Node\n"
           "def f():\n    import oedipus_ros.cli.sim\n    from ...x import y\n")
    got = imports_of("oedipus_ros.tether.fake", src)
    assert {"oedipus_ros.ros", "oedipus_ros.ros.topics", "oedipus_ros.tether.profile", "rclpy.node",
            "oedipus_ros.cli.sim"} <= got
    assert "oedipus_ros.tether.topics" not in got
    assert "oedipus_ros.ros.topics" in imports_of("oedipus_ros.analysis", "from ..ros import topics", is_package=True)
    names = {"oedipus_ros.ros", "oedipus_ros.ros.topics", "oedipus_ros.tether", "oedipus_ros.tether.profile",
             "oedipus_ros.cli", "oedipus_ros.cli.sim"}
    edges = edges_of("oedipus_ros.tether.fake", src, names)
    # `from . import profile` is the sibling, not the tether package's __init__
    assert edges == {"oedipus_ros.ros.topics", "oedipus_ros.tether.profile", "oedipus_ros.cli.sim"}, edges
    assert edges_of("oedipus_ros.tether.fake", "from . import TetherProfile\n", names) == {"oedipus_ros.tether"}


def _with(**extra: str) -> dict[str, tuple[str, bool]]:
    mods = package_modules()
    for name, src in extra.items():
        dotted = name.replace("__", ".")
        mods[dotted.removesuffix(".init")] = (src, dotted.endswith(".init"))
    return mods


@pytest.mark.parametrize(("name", "source", "fragment"), [
    ("oedipus_ros.dynamics.fake", "import rclpy\n", "imports ROS (rclpy)"),
    ("oedipus_ros.bag.fake", "def f():\n    from std_msgs.msg import Header  # why\n", "imports ROS (std_msgs.msg)"),
    ("oedipus_ros.analysis.fake", "from ..ros import topics\n", "imports upward: oedipus_ros.ros.topics"),
    ("oedipus_ros.scenario.fake", "from ..nodes.tether_node import TetherNode\n", "imports upward"),
    ("oedipus_ros.sweep.fake", "from ..cli.sim import main\n", "imports upward: oedipus_ros.cli.sim"),
    ("oedipus_ros.ros.fake", "from ..cli import sim\n", "imports upward"),
    ("oedipus_ros.nodes.fake", "from ..graph.mission import run_mission\n", "imports upward"),
    ("oedipus_ros.dynamics.fake", "def f():\n    from ..coupled import kernel  # deferred\n", "imports upward"),
    ("oedipus_ros.dynamics.fake", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                  "    from ..scenario import Scenario\n", "imports upward"),
    ("oedipus_ros.cli.sim", "import rclpy\n", "imports ROS"),
    ("oedipus_ros.graph_names", "from .scenario import Scenario\n", "is neutral"),
    ("oedipus_ros.errors", "from .bag import BagReader\n", "is neutral"),
    ("oedipus_ros.newthing", "x = 1\n", "is on no floor"),
])
def test_a_forbidden_import_is_caught(name, source, fragment):
    mods = package_modules()
    mods[name] = (source, False)
    found = violations(mods)
    assert any(name in v and fragment in v for v in found), found


def test_a_module_cycle_is_caught_deferred_or_not():
    mods = _with(oedipus_ros__tether__fake_a="from .fake_b import g\n",
                 oedipus_ros__tether__fake_b="def g():\n    from .fake_a import f  # deferred\n")
    assert "import cycle among modules: oedipus_ros.tether.fake_a <-> oedipus_ros.tether.fake_b" in violations(mods)


def test_a_cycle_through_a_reexporting_init_is_caught():
    mods = _with(oedipus_ros__fakepkg__init="from .loader import load\n",
                 oedipus_ros__fakepkg__loader="from . import helper\nfrom . import load_default\n\ndef load(): ...\n",
                 oedipus_ros__fakepkg__helper="x = 1\n")
    found = violations(mods)
    assert "import cycle among modules: oedipus_ros.fakepkg <-> oedipus_ros.fakepkg.loader" in found, found
    # a sibling taken with `from . import helper` is not a cycle through the __init__
    assert not any("fakepkg.helper" in v and "cycle" in v for v in found)


def test_a_subpackage_cycle_is_caught():
    # coning and magnetometer share a floor: no upward edge, no module cycle, but the units reach each other
    mods = _with(oedipus_ros__coning__fake="from ..magnetometer.fake import a\n",
                 oedipus_ros__magnetometer__fake="from ..coning.other import b\na = 1\n",
                 oedipus_ros__coning__other="b = 1\n")
    found = violations(mods)
    assert "import cycle among subpackages: oedipus_ros.coning <-> oedipus_ros.magnetometer" in found, found
    assert not any("cycle among modules" in v for v in found), found


def test_every_function_local_import_says_why():
    assert unexplained_local_imports(package_modules()) == []


def test_an_unexplained_function_local_import_is_caught():
    mods = {"oedipus_ros.tether.fake": ("def f():\n    import numpy\n\n    x = 1\n    import scipy  # why\n", False),
            "oedipus_ros.tether.ok": ("def f():\n    import dask  # optional extra\n\n"
                                      "def g():\n    # start-up: measured\n    import scipy\n    import numpy\n", False)}
    assert unexplained_local_imports(mods) == [
        "oedipus_ros.tether.fake:2 imports inside a function without a comment saying why"]


def test_allowed_imports_pass():
    mods = package_modules()
    mods["oedipus_ros.nodes.fake"] = ("import rclpy\nfrom ..ros import topics\nfrom ..scenario import build\n", False)
    mods["oedipus_ros.cli.fake"] = ("from ..graph.mission import run_mission\nfrom ._entry import command\n", False)
    mods["oedipus_ros.analysis.fake"] = ("from .. import graph_names\nfrom ..bag import BagReader\n", False)
    mods["oedipus_ros.graph.fake"] = ("def f():\n    # start-up: measured\n    from .mission import run_mission\n",
                                      False)
    assert violations(mods) == []


def test_the_layout_page_names_every_floor_and_console_script():
    """docs/DEVELOPING.md's Layout section lists every subpackage and top-level module of oedipus_ros/ and every
    console script of pyproject.toml, and the floors in the order of :data:`FLOORS`."""
    import re
    import tomllib

    repo = ROOT.parent
    page = (repo / "docs" / "DEVELOPING.md").read_text(encoding="utf-8")
    layout = page.split("## Layout", 1)[1].split("\n## ", 1)[0]
    tree = layout.split("```", 2)[1]
    listed = set(re.findall(r"^  ([a-z_]+)(?:/|\.py)", tree, flags=re.M))
    on_disk = {p.name.removesuffix(".py") for p in ROOT.iterdir()
               if (p.is_dir() and (p / "__init__.py").exists()) or (p.suffix == ".py" and p.name != "__init__.py")}
    assert on_disk - listed == set(), f"missing from docs/DEVELOPING.md's Layout: {sorted(on_disk - listed)}"
    assert listed - on_disk == set(), f"in docs/DEVELOPING.md's Layout but not in oedipus_ros/: {sorted(listed - on_disk)}"
    scripts = tomllib.loads((repo / "pyproject.toml").read_text())["project"]["scripts"]
    missing = [s for s in scripts if not re.search(rf"(?<![\w-]){re.escape(s)}(?![\w-])", layout)]
    assert missing == [], f"console scripts missing from docs/DEVELOPING.md's Layout: {missing}"
    floors = layout.split("Floors", 1)[1]
    order = [floors.find(f"`{p.removeprefix('oedipus_ros.') or 'oedipus_ros'}`") for f in FLOORS for p in f[:1]]
    assert -1 not in order and order == sorted(order), "docs/DEVELOPING.md's floors are not those of FLOORS, in order"


# ------------------------------------------------------------------------ one error root, one exit map


#: The modules users import (README, "From Python", "Public modules"): each subpackage's __init__ and these. Only
#: they declare ``__all__``; every other module is an implementation detail of its subpackage.
PUBLIC_MODULES = {"oedipus_ros.errors", "oedipus_ros.graph_names", "oedipus_ros.graph.mission",
                  "oedipus_ros.graph.launch_layout",
                  "oedipus_ros.coupled.lumped", "oedipus_ros.coupled.energy"}


def test_all_only_on_public_modules():
    mods = package_modules()
    declaring = {name for name, (src, _) in mods.items()
                 if any(isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                          for t in n.targets) for n in _parse(src).body)}
    packages = {name for name, (_, is_pkg) in mods.items() if is_pkg}
    assert declaring - packages == PUBLIC_MODULES
    readme = (ROOT.parent / "README.md").read_text(encoding="utf-8")
    section = readme.split("Public modules", 1)[1].split("\n\n", 1)[0]
    assert all(f"`{m}`" in section for m in PUBLIC_MODULES), "README's Public modules paragraph"


#: Exception classes defined outside oedipus_ros.errors, each with why it is not one users catch.
INTERNAL_EXCEPTIONS = {
    "oedipus_ros.bag.definitions.DefinitionNotFoundError": "a BagError to callers; the writer catches it",
    "oedipus_ros.cdr.LayoutMismatch": "the fixed-layout decoder's signal to decode message by message",
    "oedipus_ros.ros.stop.Terminated": "SIGTERM as a KeyboardInterrupt (exit 130 like Ctrl-C)",
}


def test_one_error_root_and_few_kinds_under_it():
    """Every error users catch is in oedipus_ros.errors, under OedipusError, at most 8 kinds under the
    root; any other exception class of the package is private or listed in INTERNAL_EXCEPTIONS."""
    import importlib
    import inspect

    from oedipus_ros import errors

    public = {n: c for n, c in inspect.getmembers(errors, inspect.isclass)
              if issubclass(c, BaseException) and c.__module__ == errors.__name__}
    assert set(public) == set(errors.__all__)
    assert all(issubclass(c, errors.OedipusError) for c in public.values())
    assert 1 < len(public) - 1 <= 8, sorted(public)
    elsewhere = set()
    for name, (src, _is_pkg) in package_modules().items():
        if name == errors.__name__ or "Exception" not in src and "Error" not in src and "Interrupt" not in src:
            continue
        mod = importlib.import_module(name)
        for cls_name, cls in inspect.getmembers(mod, inspect.isclass):
            if issubclass(cls, BaseException) and cls.__module__ == name and not cls_name.startswith("_"):
                elsewhere.add(f"{name}.{cls_name}")
    assert elsewhere == set(INTERNAL_EXCEPTIONS)


@pytest.mark.parametrize(("make", "code", "line"), [
    (lambda: __import__("oedipus_ros.scenario", fromlist=["x"]).ScenarioError("bad", key="a.b"), 2,
     "prog: error: a.b: bad"),
    (lambda: __import__("oedipus_ros.errors", fromlist=["x"]).IntegrationError(
        "diverged at t = 3 s", time=3.0, reason="divergence"), 3, "prog: integration failed: diverged at t = 3 s"),
    (lambda: __import__("oedipus_ros.errors", fromlist=["x"]).BagError("f.mcap: bad magic"), 2,
     "prog: error: f.mcap: bad magic"),
    (lambda: __import__("oedipus_ros.errors", fromlist=["x"]).RunError("worker died"), 3,
     "prog: error: worker died"),
    (lambda: FileNotFoundError(2, "No such file or directory", "x.yaml"), 2,
     "prog: error: x.yaml: No such file or directory"),
    (KeyboardInterrupt, 130, "prog: interrupted"),
])
def test_the_entry_helper_maps_errors_to_one_line_and_exit_code(make, code, line, capsys):
    from oedipus_ros.cli._entry import command

    @command("prog")
    def main(argv=None):
        raise make()

    assert main([]) == code
    assert capsys.readouterr().err == line + "\n"


def test_the_entry_helper_keeps_the_traceback_of_a_bug():
    from oedipus_ros.cli._entry import command

    @command("prog")
    def main(argv=None):
        raise ZeroDivisionError

    with pytest.raises(ZeroDivisionError):
        main([])

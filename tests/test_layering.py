"""The house's rules (SPEC §8), checked on the source: who may import whom.

- No node package (sim, sensors, locator) imports another node package or the user's door
  (``scourwatch``); each may import ``bridge_model``, ``msgs_schema`` and, in its ``node.py``,
  ``scour_ros``.
- ROS (rclpy and the ``scour_ros`` edge) only in node modules, the launcher and the bag
  recorder/replayer: the cores are tested without DDS.
- No import cycle between the project's modules, counting imports inside functions too: so no
  function-level import exists to dodge one.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = (
    "bridge_model",
    "scour_sim_node",
    "sensor_nodes",
    "locator_node",
    "msgs_schema",
    "scour_ros",
    "scourwatch",
)
NODE_PACKAGES = ("scour_sim_node", "sensor_nodes", "locator_node")
ROS_ALLOWED = (
    "scour_sim_node.node",
    "sensor_nodes.node",
    "locator_node.node",
    "scourwatch.graph.launch",
    "scourwatch.graph.monitor",
    "scourwatch.graph.nodes",
    "scourwatch.bag.recorder",
    "scourwatch.bag.replay",
    "scourwatch.live.echo",
    "scourwatch.live.foxglove_bridge",
)


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


def _imports(path: Path) -> set[str]:
    """Every module name imported anywhere in the file (top level or inside a function)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def _project(names: set[str], modules: dict[str, Path]) -> set[str]:
    return {n for n in names if n in modules}


def test_no_node_package_imports_another_or_the_cli() -> None:
    modules = _modules()
    bad = []
    for name, path in modules.items():
        own = name.split(".")[0]
        if own not in NODE_PACKAGES:
            continue
        for imp in _imports(path):
            top = imp.split(".")[0]
            if (top in NODE_PACKAGES and top != own) or top == "scourwatch":
                bad.append(f"{name} imports {imp}")
            if top == "scour_ros" and not name.endswith(".node"):
                bad.append(f"{name} imports {imp} (only node.py may)")
    assert not bad, "\n".join(bad)


def test_ros_only_at_the_edges() -> None:
    bad = []
    for name, path in _modules().items():
        if name.startswith("scour_ros") or name in ROS_ALLOWED:
            continue
        for imp in _imports(path):
            if imp.split(".")[0] in ("rclpy", "scour_ros"):
                bad.append(f"{name} imports {imp}")
    assert not bad, "\n".join(bad)


def test_no_import_cycle_between_modules() -> None:
    modules = _modules()
    graph = {m: _project(_imports(p), modules) - {m} for m, p in modules.items()}
    # A package's __init__ is imported with each of its modules; it must not close a loop either.
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                return [*stack[stack.index(n) :], n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state:
            cycle = visit(m)
            assert cycle is None, " → ".join(cycle)


def test_the_rules_can_fail() -> None:
    """The checker sees an import inside a function (the way a cycle used to be dodged)."""
    src = ROOT / "tests" / "_layering_probe.py"
    src.write_text("def f():\n    from locator_node.buffer import SensorBuffer\n")
    try:
        assert "locator_node.buffer" in _imports(src)
    finally:
        src.unlink()


ROOMS = ("graph", "security", "studies", "live", "bag", "design", "recordings")
"""``scourwatch``'s rooms; ``scourwatch.cli`` is the door that ties them together."""


def _room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "scourwatch" and len(parts) > 1 else None


def test_the_cli_imports_the_rooms_never_the_other_way() -> None:
    bad = []
    for name, path in _modules().items():
        room = _room(name)
        if room in (None, "cli", "__main__"):
            continue
        for imp in _imports(path):
            if _room(imp) == "cli":
                bad.append(f"{name} imports {imp}")
            if room == "studies" and _room(imp) == "graph":
                bad.append(f"{name} imports {imp} (a study never runs the graph's code)")
    assert not bad, "\n".join(bad)


def test_every_module_of_scourwatch_lives_in_a_room() -> None:
    door = ("scourwatch", "scourwatch.__main__")
    mine = [n for n in _modules() if n.split(".")[0] == "scourwatch" and n not in door]
    loose = [n for n in mine if _room(n) not in (*ROOMS, "cli")]
    assert not loose, loose


def test_no_module_imports_another_modules_private_name() -> None:
    bad = []
    for name, path in [
        *_modules().items(),
        *((f"tests.{p.stem}", p) for p in (ROOT / "tests").rglob("*.py")),
    ]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                bad += [
                    f"{name}: {node.module}.{a.name}" for a in node.names if a.name[:1] == "_" != a.name[:2]
                ]
    assert not bad, "\n".join(bad)


def test_each_room_imports_alone() -> None:
    import subprocess
    import sys

    for room in (*ROOMS, "cli"):
        r = subprocess.run(
            [sys.executable, "-c", f"import scourwatch.{room}"], capture_output=True, text=True
        )
        assert r.returncode == 0, r.stderr


def test_each_room_exports_its_public_names_lazily() -> None:
    """``from scourwatch.<room> import name`` for every name of its ``__all__``, each the object its
    module defines; no export shadows a module of the room; importing a room imports none of them."""
    import importlib
    import subprocess
    import sys

    for room in ROOMS:
        package = importlib.import_module(f"scourwatch.{room}")
        assert package.__all__, room
        modules = {p.stem for p in (ROOT / "scourwatch" / room).glob("*.py")}
        assert not set(package.__all__) & modules, room
        for name in package.__all__:
            value = getattr(package, name)
            assert value.__module__.startswith(f"scourwatch.{room}."), (room, name)
    probe = (
        "import sys, scourwatch.studies;"
        "print(len([m for m in sys.modules if m.startswith('scourwatch.studies.')]))"
    )
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert r.stdout.strip() == "0", r.stdout + r.stderr

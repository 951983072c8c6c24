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
    "scourwatch.launch",
    "scourwatch.bag.recorder",
    "scourwatch.bag.replay",
    "scourwatch.echo",
    "scourwatch.foxglove_bridge",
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

"""ROS 2 message definitions for MCAP schemas, read from the installed `.msg` files (never typed in).

The `ros2msg` schema encoding wants the full definition: the type's own text, then every type it
depends on, each after a line of 80 '=' and a `MSG: pkg/Type` line (rosbag2 writes the same).
"""

from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}  # fmt: skip
SEPARATOR = "=" * 80


class SchemaError(LookupError):
    """A message definition could not be found among the installed interface packages."""


def share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(sys.prefix) / "share")
    return [d for d in dict.fromkeys(dirs) if d.is_dir()]


def _split(type_name: str) -> tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' → (pkg, Type)."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f"{type_name!r} is not a ROS message type name (pkg/msg/Type)")


@lru_cache(maxsize=256)
def msg_file(type_name: str) -> Path:
    pkg, name = _split(type_name)
    for d in share_dirs():
        p = d / pkg / "msg" / f"{name}.msg"
        if p.is_file():
            return p
    raise SchemaError(
        f"no installed definition for {pkg}/msg/{name} (looked in {', '.join(map(str, share_dirs()))})"
    )


def _dependencies(pkg: str, text: str) -> list[str]:
    deps = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line or "=" in line.split()[0]:
            continue
        field_type = re.sub(r"(\[.*\]|<=\d+)$", "", line.split()[0])
        field_type = re.sub(r"<=\d+", "", field_type)
        if field_type in PRIMITIVES or line.split()[0].split("<=")[0] in PRIMITIVES:
            continue
        if len(line.split()) >= 2 and "=" in line.split()[1]:
            continue  # a constant of primitive type
        if "/" in field_type:
            dep_pkg, dep = field_type.split("/")[0], field_type.split("/")[-1]
        elif field_type == "Header":
            dep_pkg, dep = "std_msgs", "Header"
        else:
            dep_pkg, dep = pkg, field_type
        deps.append(f"{dep_pkg}/msg/{dep}")
    return deps


@lru_cache(maxsize=256)
def full_definition(type_name: str) -> str:
    """The `ros2msg` schema text of a type: itself, then each dependency once, depth first."""
    pkg, _name = _split(type_name)
    root = msg_file(type_name).read_text()
    seen: list[str] = []
    stack = list(reversed(_dependencies(pkg, root)))
    while stack:
        dep = stack.pop()
        if dep in seen:
            continue
        seen.append(dep)
        dpkg, _ = _split(dep)
        stack.extend(reversed(_dependencies(dpkg, msg_file(dep).read_text())))
    parts = [root.rstrip("\n")]
    for dep in seen:
        dpkg, dname = _split(dep)
        parts.append(f"{SEPARATOR}\nMSG: {dpkg}/{dname}\n{msg_file(dep).read_text().rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


@lru_cache(maxsize=256)
def type_hash(type_name: str) -> str:
    """RIHS01 type description hash from the installed `.json` beside the `.msg` ('' if absent)."""
    try:
        data = json.loads(msg_file(type_name).with_suffix(".json").read_text())
    except (OSError, ValueError, SchemaError):
        return ""
    pkg, name = _split(type_name)
    for h in data.get("type_hashes", []):
        if h.get("type_name") == f"{pkg}/msg/{name}":
            return str(h.get("hash_string", ""))
    return ""

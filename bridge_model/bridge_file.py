"""Read a bridge file into the typed config every model of the project takes.

Every key is checked; anything wrong is one ``ConfigError`` line that names the field as the
file spells it (``supports[2].pile.length_m = 14.7: must be a whole number of element_m = 0.5 m
elements``). Numbers PyYAML reads as text (``35.0e9``) are read as the numbers meant.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from bridge_model.config import (
    BridgeConfig,
    ConfigError,
    Material,
    Mesh,
    Section,
    SensorSpec,
    Soil,
    build_dataclass,
    is_multiple,
    yaml_number,
)
from bridge_model.layout import BridgeLayout, SoilLayer, SupportLayout
from bridge_model.names import SENSOR_NAMES

TOP_KEYS = (
    "name",
    "material",
    "element_m",
    "damping_ratio",
    "deck",
    "spans_m",
    "soil",
    "supports",
    "sensors",
)
SUPPORT_KEYS = ("name", "title", "column_height_m", "column", "pile", "soil", "freezes")
PILE_KEYS = ("EI", "rho_A", "length_m")
SENSOR_KEYS = ("name", "support", "height_m")
KEY_DOCS: dict[str, str] = {
    "name": "text: the bridge's name in reports (default `a bridge`)",
    "material": "one material for every member: `E`, `rho` (below; default concrete 35 GPa, 2400 kg/m³)",
    "element_m": "m: the mesh's element length; every span, column height, pile length and sensor"
    " height is a whole number of them (default 0.5)",
    "damping_ratio": "Rayleigh damping ratio ζ on modes 1 and 2, in [0, 1) (default 0.02)",
    "deck": "the deck's section: `EI`, `rho_A` (below)",
    "spans_m": "span lengths left to right, m (N spans → N + 1 supports)",
    "soil": "the bridge's soil, API sand (keys below; default the paper's medium dense sand)",
    "supports": "one entry per support, left to right (keys `supports[k].…`)",
    "sensors": "optional: accelerometers on the columns (keys `sensors[i].…`); `scourwatch design"
    " --write` proposes them",
    "supports[k].name": "required, `[a-z][a-z0-9_]*`, unique: names the support in topics and alerts",
    "supports[k].title": "text for reports (default: the name)",
    "supports[k].column_height_m": "required, m: deck level above the pile head (the ground)",
    "supports[k].column": "required: the column's section, `EI`, `rho_A`",
    "supports[k].pile": "required: the pile line, `EI`, `rho_A` and `length_m` (m below the pile head,"
    " at least two elements)",
    "supports[k].soil": "this support's overrides of the bridge's soil keys, and optional `layers`",
    "supports[k].soil.layers": "from the pile head down, each `to_m` (m below the pile head; the"
    " deepest reaches the toe) with any soil keys it overrides",
    "supports[k].freezes": "true/false: its ground can freeze in winter (default: true at the two end"
    " supports)",
    "sensors[i].name": "required, e.g. `S1`, unique: names the sensor's topics",
    "sensors[i].support": "required: the support whose column carries it",
    "sensors[i].height_m": "required, m above the pile head, on the column (0 to its height)",
}
"""What every structural key of a bridge file means (the section, material and soil keys are the
config dataclasses' own fields); rendered into docs/bridges.md by ``python -m tools.docs``."""
NAME = re.compile(r"[a-z][a-z0-9_]*\Z")
PAPER_FILE = Path(__file__).resolve().parents[1] / "bridges" / "paper.yaml"
"""The paper's bridge as a bridge file (the same model as ``BridgeConfig()``)."""


def load_bridge(path: str | Path) -> BridgeConfig:
    """The bridge of a bridge file; ConfigError (one line, prefixed by the path) if it is not one."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read the bridge file: {_first_line(exc)}") from None
    try:
        return bridge_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def sensor_names(path: str | Path) -> tuple[str, ...]:
    """The sensors of a bridge file, as listed ("": the paper's S1–S4); ConfigError as ``load_bridge``."""
    if not str(path):
        return SENSOR_NAMES
    layout = load_bridge(path).bridge
    return tuple(s.name for s in layout.sensors) if layout is not None else SENSOR_NAMES


def bridge_from_dict(data: Any) -> BridgeConfig:
    """The bridge a bridge file's mapping describes (every field checked, see the module)."""
    data = _mapping(data, "the bridge file", TOP_KEYS)
    for key in ("spans_m", "supports", "deck"):
        if key not in data:
            raise ConfigError(f"{key}: missing (a bridge file needs deck, spans_m and supports)")
    element_m = _positive(data.get("element_m", Mesh().element_m), "element_m")
    damping = yaml_number(data.get("damping_ratio", 0.02), "damping_ratio")
    if not 0.0 <= damping < 1.0:
        raise ConfigError(f"damping_ratio = {damping:g}: must be in [0, 1)")
    material = _build(Material(), data.get("material", {}), "material")
    soil = _build(Soil(), data.get("soil", {}), "soil")
    spans = _spans(data["spans_m"], element_m)
    supports = _supports(data["supports"], spans, soil, element_m)
    name = data.get("name", "a bridge")
    if not isinstance(name, str):
        raise ConfigError(f"name = {name!r}: must be text")
    layout = BridgeLayout(name, _section(data["deck"], "deck"), supports)
    sensors = _sensors(data.get("sensors", []), layout, element_m)
    layout = BridgeLayout(name, layout.deck, supports, sensors)
    return BridgeConfig(
        material=material, soil=soil, mesh=Mesh(element_m), damping_ratio=damping, bridge=layout
    )


def _spans(raw: Any, element_m: float) -> list[float]:
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"spans_m = {raw!r}: must be a list of one or more span lengths, m")
    spans = [_positive(v, f"spans_m[{i}]") for i, v in enumerate(raw)]
    for i, v in enumerate(spans):
        _on_mesh(v, element_m, f"spans_m[{i}]")
    return spans


def _supports(raw: Any, spans: Sequence[float], soil: Soil, element_m: float) -> tuple[SupportLayout, ...]:
    need = len(spans) + 1
    if not isinstance(raw, list) or len(raw) != need:
        got = f"{len(raw)} entries" if isinstance(raw, list) else repr(raw)
        raise ConfigError(f"supports: {got} for {len(spans)} span(s): need {need} (N spans → N + 1 supports)")
    x = [sum(spans[:k]) for k in range(need)]
    out: list[SupportLayout] = []
    for k, entry in enumerate(raw):
        out.append(_support(entry, f"supports[{k}]", x[k], soil, element_m, end=k in (0, need - 1)))
    names = [s.name for s in out]
    for k, n in enumerate(names):
        if n in names[:k]:
            raise ConfigError(f"supports[{k}].name = {n!r}: used twice (support names must be unique)")
    return tuple(out)


def _support(raw: Any, where: str, x_m: float, soil: Soil, element_m: float, end: bool) -> SupportLayout:
    d = _mapping(raw, where, SUPPORT_KEYS)
    for key in ("name", "column_height_m", "column", "pile"):
        if key not in d:
            raise ConfigError(f"{where}.{key}: missing")
    name = d["name"]
    if not isinstance(name, str) or not NAME.match(name):
        raise ConfigError(f"{where}.name = {name!r}: must match [a-z][a-z0-9_]* (it names topics and alerts)")
    title = d.get("title", name)
    if not isinstance(title, str):
        raise ConfigError(f"{where}.title = {title!r}: must be text")
    height = _on_mesh(
        _positive(d["column_height_m"], f"{where}.column_height_m"), element_m, f"{where}.column_height_m"
    )
    pile_raw = _mapping(d["pile"], f"{where}.pile", PILE_KEYS)
    if "length_m" not in pile_raw:
        raise ConfigError(f"{where}.pile.length_m: missing")
    length = _positive(pile_raw["length_m"], f"{where}.pile.length_m")
    _on_mesh(length, element_m, f"{where}.pile.length_m")
    if length < 2 * element_m - 1e-9:
        raise ConfigError(
            f"{where}.pile.length_m = {length:g}: must be at least two elements ({2 * element_m:g} m)"
        )
    pile = _section({k: v for k, v in pile_raw.items() if k != "length_m"}, f"{where}.pile")
    own_soil, layers = _support_soil(d.get("soil", {}), f"{where}.soil", soil, length)
    freezes = d.get("freezes", end)
    if not isinstance(freezes, bool):
        raise ConfigError(f"{where}.freezes = {freezes!r}: must be true or false")
    column = _section(d["column"], f"{where}.column")
    return SupportLayout(name, title, x_m, height, column, pile, length, own_soil, layers, freezes)


def _support_soil(raw: Any, where: str, soil: Soil, length_m: float) -> tuple[Soil, tuple[SoilLayer, ...]]:
    """A support's soil: the bridge's with this support's overrides, and its optional layers."""
    known = (*Soil.__dataclass_fields__, "layers")
    d = dict(_mapping(raw, where, known))
    layers_raw = d.pop("layers", None)
    own = _build(soil, d, where)
    if layers_raw is None:
        return own, ()
    if not isinstance(layers_raw, list) or not layers_raw:
        raise ConfigError(f"{where}.layers = {layers_raw!r}: must be a list of layers, each with to_m")
    layers: list[SoilLayer] = []
    for i, entry in enumerate(layers_raw):
        w = f"{where}.layers[{i}]"
        e = dict(_mapping(entry, w, ("to_m", *Soil.__dataclass_fields__)))
        if "to_m" not in e:
            raise ConfigError(f"{w}.to_m: missing (the depth below the pile head the layer reaches)")
        to_m = _positive(e.pop("to_m"), f"{w}.to_m")
        if layers and to_m <= layers[-1].to_m:
            raise ConfigError(
                f"{w}.to_m = {to_m:g}: must be deeper than the layer above ({layers[-1].to_m:g} m)"
            )
        layers.append(SoilLayer(to_m, _build(own, e, w)))
    if layers[-1].to_m < length_m - 1e-9:
        raise ConfigError(
            f"{where}.layers[{len(layers) - 1}].to_m = {layers[-1].to_m:g}: the deepest layer must "
            f"reach the pile toe ({length_m:g} m)"
        )
    return own, tuple(layers)


def _sensors(raw: Any, layout: BridgeLayout, element_m: float) -> tuple[SensorSpec, ...]:
    if not isinstance(raw, list):
        raise ConfigError(f"sensors = {raw!r}: must be a list of {{name, support, height_m}}")
    out: list[SensorSpec] = []
    for i, entry in enumerate(raw):
        w = f"sensors[{i}]"
        d = _mapping(entry, w, SENSOR_KEYS)
        for key in SENSOR_KEYS:
            if key not in d:
                raise ConfigError(f"{w}.{key}: missing")
        name, support = d["name"], d["support"]
        if not isinstance(name, str) or not re.match(r"[A-Za-z][A-Za-z0-9_]*\Z", name):
            raise ConfigError(f"{w}.name = {name!r}: must be a name such as S1")
        if any(s.name == name for s in out):
            raise ConfigError(f"{w}.name = {name!r}: used twice (sensor names must be unique)")
        if support not in layout.names:
            raise ConfigError(
                f"{w}.support = {support!r}: not a support (the bridge's: {', '.join(layout.names)})"
            )
        height = yaml_number(d["height_m"], f"{w}.height_m")
        column = layout.support(support).column_height_m
        if not 0.0 <= height <= column + 1e-9:
            raise ConfigError(
                f"{w}.height_m = {height:g}: must be on its column, 0–{column:g} m above the pile head"
            )
        _on_mesh(height, element_m, f"{w}.height_m")
        out.append(SensorSpec(name, support, height))
    return tuple(out)


def _mapping(raw: Any, where: str, known: Sequence[str]) -> Mapping[str, Any]:
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(known), key=str)
    if unknown:
        raise ConfigError(f"{_join(where, unknown[0])}: unknown key (known: {', '.join(known)})")
    return raw


def _join(where: str, key: Any) -> str:
    return str(key) if where == "the bridge file" else f"{where}.{key}"


def _section(raw: Any, where: str) -> Section:
    d = _mapping(raw, where, ("EI", "rho_A"))
    for key in ("EI", "rho_A"):
        if key not in d:
            raise ConfigError(f"{where}.{key}: missing")
    return Section(_positive(d["EI"], f"{where}.EI"), _positive(d["rho_A"], f"{where}.rho_A"))


def _build(default: Any, raw: Any, where: str) -> Any:
    """``build_dataclass`` (its errors already name ``where``), an empty block as no overrides."""
    return build_dataclass(default, raw if raw is not None else {}, where)


def _positive(raw: Any, where: str) -> float:
    value = yaml_number(raw, where)
    if not value > 0 or value == float("inf"):
        raise ConfigError(f"{where} = {value:g}: must be positive")
    return value


def _on_mesh(value: float, element_m: float, where: str) -> float:
    if not is_multiple(value, element_m):
        raise ConfigError(
            f"{where} = {value:g}: must be a whole number of element_m = {element_m:g} m elements"
        )
    return value


def _first_line(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__

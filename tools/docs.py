"""The generated parts of the README and the docs pages: the topic and parameter tables (from the
one contract and parameter table), the study's and the sensor sweep's tables (from their committed
reports), the speeds (from the committed benchmark) and the layout (from the packages' docstrings).

``python -m tools.docs`` rewrites them in place between their markers; a test fails when a page
has drifted from its source.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

from msgs_schema import contract, params

README = Path(__file__).resolve().parents[1] / "README.md"
MARK = "<!-- generated: {name} (python -m tools.docs) -->"
END = "<!-- end: {name} -->"


def _qos(q: contract.Qos) -> str:
    return f"{q.reliability}, {q.durability.replace('_', ' ')}, depth {q.depth}"


def topic_table() -> str:
    """Every topic of the contract (one row for the per-sensor ones, Sx)."""
    rows = ["| topic | type | QoS | rate | from → to |", "|---|---|---|---|---|"]
    seen: set[str] = set()
    for t in contract.all_topics():
        name = re.sub(r"/S\d\b", "/Sx", t.name)
        if name in seen:
            continue
        seen.add(name)
        note = "" if t.recorded else " (not recorded)"
        rows.append(f"| `{name}` | `{t.type}` | {_qos(t.qos)} | {t.rate} | {t.doc}{note} |")
    return "\n".join(rows)


def _range(spec: params.Param) -> str:
    if spec.choices:
        return " / ".join(spec.choices)
    lo = "" if spec.low is None else f"≥ {spec.low:g}"
    hi = "" if spec.high is None else f"≤ {spec.high:g}"
    return ", ".join(x for x in (lo, hi) if x)


def param_table() -> str:
    """Every node's parameters: type, default, range, meaning."""
    kinds = {bool: "bool", int: "int", float: "double", str: "string"}
    rows = ["| node | parameter | type | default | range | meaning |", "|---|---|---|---|---|---|"]
    for node, table in params.NODES.items():
        for name, spec in {**table, **params.COMMON}.items():
            default = "required" if spec.required else f"`{spec.default!r}`"
            doc = spec.doc.replace("|", "\\|")
            rows.append(
                f"| {node} | `{name}` | {kinds[type(spec.default)]} | {default} | {_range(spec)} | {doc} |"
            )
    return "\n".join(rows)


STUDY_REPORT = README.parent / "docs" / "study" / "report.md"


def study_block() -> str:
    """The committed study's targets table and departure line, as ``docs/study/report.md`` has them
    (so the README quotes the report it links to, never a number typed by hand)."""
    if not STUDY_REPORT.exists():
        return "(no committed study report: run make study and copy out/study to docs/study)"
    lines = STUDY_REPORT.read_text().splitlines()
    out = [ln for ln in lines if ln.startswith(("Seeds (docs/seeds.json)", "Seed "))]
    start = lines.index("## Targets") + 2
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    out += ["", *lines[start:end], ""]
    out += [ln for ln in lines if ln.startswith("Departure detection:")]
    return "\n".join(out)


SENSOR_REPORT = README.parent / "docs" / "study" / "sensors" / "report.md"


def sensor_block() -> str:
    """The committed accelerometer sweep's tables and plot (docs/study/sensors/report.md)."""
    if not SENSOR_REPORT.exists():
        return "(no committed sweep: run make study-sensors and copy out/study-sensors to docs/study/sensors)"
    lines = SENSOR_REPORT.read_text().splitlines()
    out = [ln for ln in lines if ln.startswith(("Seeds (docs/seeds.json)", "Seed "))]
    out += ["", "![accelerometer sweep](study/sensors/sweep.png)"]
    for title in ("## Location and false alarms", "## Departures against noise density"):
        start = next(i for i, ln in enumerate(lines) if ln.startswith(title))
        first = start + 2
        end = next(i for i in range(first, len(lines)) if not lines[i].startswith("|"))
        out += ["", lines[start].removeprefix("## ") + ":", "", *lines[first:end]]
    return "\n".join(out)


BENCH_RESULTS = README.parent / "docs" / "bench" / "results.json"


def bench_block() -> str:
    """Every speed the README quotes, from the committed benchmark (docs/bench/results.json)."""
    import json

    if not BENCH_RESULTS.exists():
        return "(no committed benchmark: run make bench)"
    b = json.loads(BENCH_RESULTS.read_text())
    m = b["machine"]
    passes = ", ".join(f"{r['realtime_factor']:.0f}×" for r in b["vbi_passes"])
    speeds = "/".join(f"{r['speed_kmh']:g}" for r in b["vbi_passes"])
    steps = [r["step_us"] for r in b["vbi_passes"]]
    g, sg, st, c = b["graph"], b["stream_graph"], b["stream"], b["campaign"]
    lines = [
        f"Measured by `make bench` at {b['commit']}, {b['date']}, on {m['cpu'] or 'an unnamed CPU'}"
        f" ({m['cores']} cores; numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}):",
        "",
        f"- a whole pass on the full-order model with VBI: {passes} real time at {speeds} km/h"
        f" ({min(steps):.1f}–{max(steps):.1f} µs a step); a scour state's set-up (assembly, full eigen"
        f" solution, operators) {b['vbi_passes'][0]['setup_s']:.2f} s",
    ]
    for r in b.get("bridges", []):
        spans = " + ".join(f"{x:g}" for x in r["spans_m"])
        lines.append(
            f"- `bridges/{r['bridge']}.yaml` ({spans} m, {r['dof_active']} active DOFs): a 60 km/h pass"
            f" {r['realtime_factor']:.0f}× real time, one scour state's cold eigen-solution"
            f" {r['eigen_solution_s']:.2f} s"
        )
    if b.get("speedup_vs_opensees"):
        lines.append(
            f"- {b['speedup_vs_opensees']:.0f}× faster than OpenSeesPy's moving-force transient of the same"
            f" mesh and Δt over a whole pass ({b['coupled_step_speedup_vs_opensees']:.0f}× per coupled step)"
        )
    if g.get("realtime_factor"):
        lines.append(
            f"- the whole graph, unpaced, held back only by its readers' flow reports (its highest lossless"
            f" pace): {g['realtime_factor']:.0f}× real time, {g['blocks_lost']} of {g['blocks_published']}"
            " blocks lost"
        )
    if st.get("realtime_factor"):
        lines.append(
            f"- the traffic-stream kernel at {st['vehicles_per_hour']:.0f} vehicles/h on one core:"
            f" {st['realtime_factor']:.1f}× real time (target ≥ {st['target_realtime_factor']:.0f}×)"
        )
    if sg.get("realtime_factor"):
        lines.append(
            f"- a {sg['stream_s']:.0f} s stream at {sg['vehicles_per_hour']:.0f} vehicles/h through every"
            f" node and the recorder, unpaced: {sg['realtime_factor']:.1f}× real time, {sg['messages_lost']}"
            f" messages lost of {sg['blocks_published']} raw blocks and their followers"
        )
    if c.get("wall_s"):
        lines.append(
            f"- a campaign year ({c['days']} days × {c['windows_per_day']} windows) decided in"
            f" {c['wall_s_365_days']:.0f} s on {c['cores']} cores (target ≤ {c['target_s_365_days']:.0f} s)"
        )
    return "\n".join(lines)


LAYOUT_PACKAGES = (
    "bridge_model", "bridge_model/fem", "scour_sim_node", "sensor_nodes", "locator_node", "msgs_schema",
    "scour_ros", "scourwatch", "scourwatch/cli", "scourwatch/graph", "scourwatch/security",
    "scourwatch/studies", "scourwatch/design", "scourwatch/live", "scourwatch/bag", "scourwatch/recordings",
    "bench", "tools",
)  # fmt: skip


def _summary(path: Path) -> str:
    """The first sentence of a module's or package's docstring (one line)."""
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    first = " ".join(doc.split("\n\n", 1)[0].split())
    return re.split(r"(?<=[a-z)])\. ", first, maxsplit=1)[0].rstrip(".")


def layout_block() -> str:
    """The repository's layout: each package's purpose (its docstring) and its modules."""
    import textwrap

    width = max(len(p) for p in LAYOUT_PACKAGES) + 2
    root, pad = README.parent, " " * width
    out = ["```"]
    for pkg in LAYOUT_PACKAGES:
        d = root / pkg
        mods = sorted(p.name for p in d.glob("*.py") if p.name not in ("__init__.py", "__main__.py"))
        init = d / "__init__.py" if (d / "__init__.py").exists() else d / mods[0]
        what = _summary(init).replace("``", "")
        out += textwrap.wrap(what, 110, initial_indent=f"{pkg + '/':<{width}}", subsequent_indent=pad)
        out += textwrap.wrap(" · ".join(mods), 110, initial_indent=pad, subsequent_indent=pad)
    out.append("```")
    return "\n".join(out)


DESIGNS = README.parent / "docs" / "design"


def design_block() -> str:
    """The committed sensor designs of the shipped bridges (docs/design/*.json, ``make design``)."""
    import json

    files = sorted(DESIGNS.glob("*.json"), key=lambda p: (p.stem != "paper", p.stem))
    if not files:
        return "(no committed designs: run make design)"
    out = []
    for path in files:
        d = json.loads(path.read_text())
        out += [
            f"`bridges/{path.stem}.yaml` ({d['bridge']}), {d['noise_density_ug_per_sqrt_hz']:g} µg/√Hz, "
            f"{d['windows_per_day']} windows a day; made at {d['commit']} on seed {d['seed']} "
            f"({d['passes']} healthy VBI passes):",
            "",
            "| sensor | support | height above pile head, m | for mode | f, Hz | σ_f one window, Hz "
            "| ∂f/∂d, Hz/m | smallest scour, one window, m | after a day, m |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for s in d["sensors"]:
            out.append(
                f"| {s['name']} | {s['support']} | {s['height_m']:.1f} | {s['mode']} "
                f"| {s['frequency_hz']:.3f} | {s['sigma_hz']:.2e} | {s['slope_hz_per_m']:.4f} "
                f"| {s['min_depth_window_m']:.2f} "
                f"| {s['min_depth_day_m']:.2f} |"
            )
        out.append("")
    return "\n".join(out).rstrip()


TRIALS = README.parent / "docs" / "bridges"


def trial_block() -> str:
    """The any-bridge locator's committed trials (docs/bridges/*_trial.json, ``make bridge-trial``)."""
    import json

    files = sorted(TRIALS.glob("*_trial.json"))
    if not files:
        return "(no committed trials: run make bridge-trial)"
    out = []
    for path in files:
        d = json.loads(path.read_text())
        out += [
            f"`{d['bridge_file']}` ({d['bridge']}), {d['noise_density_ug_per_sqrt_hz']:g} µg/√Hz, "
            f"{d['baseline_passes']} healthy passes learnt, {d['passes_per_case']} passes per case; made at "
            f"{d['commit']} on seed {d['seed']}:",
            "",
            "| scour | windows | alarmed | located at the scoured support | named an unscoured support "
            "| location undetermined | depth RMSE, m |",
            "|---|---|---|---|---|---|---|",
        ]
        for c in d["cases"]:
            scour = " + ".join(f"{k} {v:g} m" for k, v in c["scour"].items()) or "none"
            rmse = "–" if c["depth_rmse_m"] is None else f"{c['depth_rmse_m']:.2f}"
            out.append(
                f"| {scour} | {c['windows']} | {c['alarmed']} | {c['located']} | {c['wrong_support']} "
                f"| {c['undetermined']} | {rmse} |"
            )
        out += ["", *_identified_rows(d.get("identified", {}))]
    return "\n".join(out).rstrip()


def _identified_rows(identified: dict[str, dict[str, Any]]) -> list[str]:
    """How often each local mode was identified, by the trucks' direction (all the trial's windows)."""
    if not identified:
        return []
    modes = list(next(iter(identified.values()))["local_modes"])
    out = [
        "Windows in which each support's local mode was identified, by the direction the truck left in:",
        "",
        "| direction | windows | " + " | ".join(modes) + " |",
        "|---|---|" + "---|" * len(modes),
    ]
    for direction, row in identified.items():
        counts = " | ".join(str(row["local_modes"][m]) for m in modes)
        out.append(f"| {direction.replace('_', ' ')} | {row['windows']} | {counts} |")
    return [*out, ""]


TABLES = {
    "topics": topic_table,
    "parameters": param_table,
    "study": study_block,
    "sensors": sensor_block,
    "bench": bench_block,
    "layout": layout_block,
    "design": design_block,
    "trial": trial_block,
}


def field_docs(cls: type) -> dict[str, str]:
    """A dataclass's fields and the docstring under each (its source is the one place they live)."""
    import ast
    import inspect
    import itertools

    body = ast.parse(inspect.getsource(cls)).body[0].body  # type: ignore[attr-defined]
    out: dict[str, str] = {}
    for node, after in itertools.pairwise(body):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant):
                out[node.target.id] = " ".join(str(after.value.value).split())
    return out


def bridge_keys_block() -> str:
    """Every key a bridge file may hold, with its meaning (the reader's and the config's own words)."""
    from bridge_model.bridge_file import KEY_DOCS
    from bridge_model.config import Material, Section, Soil

    rows = ["| key | meaning |", "|---|---|"]
    rows += [f"| `{k}` | {v} |" for k, v in KEY_DOCS.items()]
    for where, cls in (("material", Material), ("deck, column, pile", Section), ("soil", Soil)):
        rows += [f"| `{where}`: `{k}` | {v} |" for k, v in field_docs(cls).items()]
    return "\n".join(rows)


TABLES["bridge_keys"] = bridge_keys_block

DOCS = README.parent / "docs"
PAGES = {
    README: ("bench", "layout", "design"),
    DOCS / "science.md": ("study",),
    DOCS / "graph.md": ("sensors",),
    DOCS / "ros.md": ("topics", "parameters"),
    DOCS / "bridges.md": ("bridge_keys", "trial"),
}
"""Which generated blocks each page holds (each block lives on one page)."""


def render(text: str, names: tuple[str, ...] = tuple(TABLES)) -> str:
    """``text`` with each generated block of ``names`` replaced by its current form (ValueError: a
    marker missing)."""
    for name in names:
        make = TABLES[name]
        start, end = MARK.format(name=name), END.format(name=name)
        if start not in text or end not in text:
            raise ValueError(f"the markers of the {name} block are missing ({start} … {end})")
        head, rest = text.split(start, 1)
        _, tail = rest.split(end, 1)
        text = f"{head}{start}\n{make()}\n{end}{tail}"
    return text


FOXGLOVE_LAYOUT = DOCS / "foxglove_layout.json"


def generated_files() -> dict[Path, str]:
    """Whole files generated from the code: the paper's bridge's Foxglove layout."""
    from locator_node.bridge_plan import paper_plan
    from scourwatch.live.layout import layout_text

    return {FOXGLOVE_LAYOUT: layout_text(paper_plan())}


def main() -> int:
    for path, text in generated_files().items():
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
            print(f"{path}: rewritten")
        else:
            print(f"{path}: up to date")
    for page, names in PAGES.items():
        text = page.read_text()
        new = render(text, names)
        if new != text:
            page.write_text(new)
            print(f"{page}: rewritten")
        else:
            print(f"{page}: up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())

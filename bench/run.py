"""`make bench`: simulation speed, measured side by side in one run, written to docs/bench/results.json
(committed, with the machine and the commit it ran at: the README's speed figures are generated
from it, ``python -m tools.docs``).

* scourwatch: one full pass (100 m approach, crossing, 32 s free vibration) at Δt = 1 ms on the
  full-order 861-DOF model with VBI on, best of several runs after a warm-up (JIT compile).
* OpenSeesPy (optional `bench` extra): a moving-force transient of the same mesh, springs, masses,
  Rayleigh damping and Δt over the crossing, driven step by step from Python as OpenSeesPy users do.

Machines here are noisy, so the ratio of the two, measured in the same run, is what to compare.
"""

from __future__ import annotations

import argparse
import ctypes
import glob
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.names import SENSOR_NAMES
from scour_sim_node.config import PassSpec, SimulationConfig
from scour_sim_node.vbi import Pass, bridge_dynamics
from scourwatch.studies.provenance import code_version


def machine() -> dict[str, Any]:
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import scipy

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
    }


def bench_vbi(speed_kmh: float, repeats: int, crossing_only: bool = False) -> dict[str, float]:
    spec = PassSpec(speed_kmh=speed_kmh, road_class="A", seed=1)
    sim = SimulationConfig(approach_m=0.0, free_vibration_s=0.0) if crossing_only else SimulationConfig()
    Pass(spec, sim=sim).run()  # warm-up: JIT compile / load cache, eigen-decomposition cached
    best, result = float("inf"), None
    for _ in range(repeats):
        p = Pass(spec, sim=sim)
        t0 = time.perf_counter()
        result = p.run()
        best = min(best, time.perf_counter() - t0)
    assert result is not None
    sim_s = p.duration_s
    n_steps = p.n_samples - 1
    # Cold start for one scour state: assembly + full eigen-decomposition + operators.
    bridge_dynamics.cache_clear()
    t0 = time.perf_counter()
    Pass(spec, sim=sim)
    setup = time.perf_counter() - t0
    return {
        "speed_kmh": speed_kmh,
        "crossing_only": crossing_only,
        "simulated_s": sim_s,
        "wall_s": best,
        "realtime_factor": sim_s / best,
        "step_us": best / n_steps * 1e6,
        "coupled_steps": result.meta["vbi_steps_coupled"],
        "mean_vbi_iterations": result.meta["vbi_mean_iterations"],
        "setup_s": setup,
    }


def bench_bridges(speed_kmh: float = 60.0, repeats: int = 2) -> list[dict[str, Any]]:
    """The paper's bridge file beside the three-span one: one full pass (VBI, a sensor at each
    support's pile head) and the eigen-solution of one scour state (assembly, the full
    eigen-decomposition and the step operators, cold: what a new scour state costs)."""
    from bridge_model.bridge_file import load_bridge
    from bridge_model.config import SensorSpec
    from bridge_model.fem.bridge import layout_of

    root = Path(__file__).resolve().parents[1] / "bridges"
    out = []
    for name in ("paper", "three_span"):
        config = load_bridge(root / f"{name}.yaml")
        layout = layout_of(config)
        sensors = tuple(SensorSpec(f"S{k + 1}", s.name, 0.0) for k, s in enumerate(layout.supports))
        sim = SimulationConfig(sensors=sensors)
        spec = PassSpec(speed_kmh=speed_kmh, road_class="A", seed=1)
        Pass(spec, config, sim).run()  # warm-up
        best = float("inf")
        for _ in range(repeats):
            p = Pass(spec, config, sim)
            t0 = time.perf_counter()
            p.run()
            best = min(best, time.perf_counter() - t0)
        eigen = float("inf")
        for k in range(repeats):
            state = {layout.names[-1]: 0.5 * (k + 1)}  # a state not solved before
            t0 = time.perf_counter()
            bridge_dynamics.__wrapped__(config, state, sim)  # uncached: a cold solve
            eigen = min(eigen, time.perf_counter() - t0)
        model_dofs = p.dyn.model.dof_active
        out.append({"bridge": name, "spans_m": list(layout.spans_m), "dof_active": model_dofs,
                    "realtime_factor": p.duration_s / best, "eigen_solution_s": eigen})  # fmt: skip
    return out


def _import_opensees():  # type: ignore[no-untyped-def]
    """Import openseespy, preloading the BLAS/LAPACK it bundles (its import fails without them)."""
    import importlib.util

    spec = importlib.util.find_spec("openseespylinux")  # locate without importing: that import fails
    for location in (spec.submodule_search_locations or []) if spec else []:
        for lib in sorted(glob.glob(str(Path(location) / "lib" / "*.so*"))):
            try:
                ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
            except OSError:
                pass
    import openseespy.opensees as ops

    return ops


def _opensees_model(ops: Any, cfg: BridgeConfig, dyn: Any, sim: SimulationConfig) -> str:
    """The very mesh, springs, toe fixity and Rayleigh damping of ``dyn`` in OpenSees; its integrator."""
    mesh = dyn.model.mesh
    E, rho = cfg.material.E, cfg.material.rho
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for n, (x, y) in enumerate(mesh.xy):
        ops.node(n + 1, float(x), float(y))
    ops.geomTransf("Linear", 1)
    for e_tag, e in enumerate(mesh.elements, start=1):
        s = e.section
        ops.element(
            "elasticBeamColumn",
            e_tag,
            e.i + 1,
            e.j + 1,
            s.rho_A / rho,
            E,
            s.EI,
            1,
            "-mass",
            s.rho_A,
            "-cMass",
        )
    n_nodes = mesh.n_nodes
    tag = len(mesh.elements)
    for k, sp in enumerate(dyn.model.springs):
        ground = n_nodes + 1 + k
        x, y = mesh.xy[sp.node]
        ops.node(ground, float(x), float(y))
        ops.fix(ground, 1, 1, 1)
        ops.uniaxialMaterial("Elastic", k + 1, sp.stiffness)
        tag += 1
        ops.element("zeroLength", tag, sp.node + 1, ground, "-mat", k + 1, "-dir", sp.direction + 1)
    for toe in mesh.toe_nodes.values():
        ops.fix(toe + 1, 0, 1, 0)
    ops.rayleigh(dyn.alpha, dyn.beta, 0.0, 0.0)
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-10, 10)
    ops.algorithm("Linear")
    integrator = "WilsonTheta"
    try:
        ops.integrator("WilsonTheta", sim.theta)
    except Exception:
        integrator = "Newmark"
        ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    ops.timeSeries("Constant", 1)
    return integrator


def bench_opensees(speed_kmh: float, n_steps: int) -> dict[str, Any]:
    """Moving axle loads over the deck of the same FE model, Δt = 1 ms, full order."""
    try:
        ops = _import_opensees()
    except Exception as exc:
        return {"available": False, "reason": f"openseespy not importable: {exc}"}
    cfg = BridgeConfig()
    sim = SimulationConfig()
    dyn = bridge_dynamics(cfg, ScourState(), sim)
    integrator = _opensees_model(ops, cfg, dyn, sim)
    v = speed_kmh / 3.6
    h = cfg.mesh.element_m
    loads = np.array([50.5e3, 97.6e3])
    offsets = np.array([0.0, -5.5])
    s2 = dyn.sensor_nodes[1]
    t0 = time.perf_counter()
    disp = []
    for n in range(n_steps):
        x_front = v * (n + 1) * sim.dt
        ops.remove("loadPattern", 1)
        ops.pattern("Plain", 1, 1)
        for P, off in zip(loads, offsets, strict=True):
            x = x_front + off
            if not 0.0 <= x <= cfg.geometry.deck_length_m:
                continue
            el = min(int(x / h), round(cfg.geometry.deck_length_m / h) - 1)
            xi = (x - el * h) / h
            N = [
                1 - 3 * xi**2 + 2 * xi**3,
                h * (xi - 2 * xi**2 + xi**3),
                3 * xi**2 - 2 * xi**3,
                h * (xi**3 - xi**2),
            ]
            ops.load(el + 1, 0.0, -P * N[0], -P * N[1])
            ops.load(el + 2, 0.0, -P * N[2], -P * N[3])
        if ops.analyze(1, sim.dt) != 0:
            return {"available": True, "failed_at_step": n}
        disp.append(ops.nodeDisp(s2 + 1, 1))
    wall = time.perf_counter() - t0
    ops.wipe()
    sim_s = n_steps * sim.dt
    return {
        "available": True,
        "integrator": integrator,
        "steps": n_steps,
        "simulated_s": sim_s,
        "wall_s": wall,
        "realtime_factor": sim_s / wall,
        "step_us": wall / n_steps * 1e6,
        "dof_total": int(dyn.model.dof_total),
    }


def _ros_missing() -> dict[str, Any] | None:
    """The graph benches' answer when ROS 2 or scour_msgs is not installed (None: both are)."""
    try:
        import rclpy  # noqa: F401
        import scour_msgs  # noqa: F401
    except ImportError as exc:
        return {"available": False, "reason": f"ROS 2 not installed: {exc}"}
    return None


def bench_graph(speed_kmh: float = 30.0, n_passes: int = 8) -> dict[str, Any]:
    """``n_passes`` passes end to end through every node process, unpaced: back-pressure holds the
    sim to what the graph takes, so the pace reached is the highest lossless one (zero loss checked);
    CPU per node."""
    import tempfile

    missing = _ros_missing()
    if missing is not None:
        return missing
    from scourwatch.graph.launch import run_graph
    from scourwatch.graph.nodes import RunOptions

    tmp = Path(tempfile.mkdtemp(prefix="scourwatch-bench-"))
    scenario = tmp / "one_pass.yaml"
    scenario.write_text(
        "seed: 5\nfree_vibration_s: 32\nsnr: 10\nbaseline_passes: 2\npasses:\n"
        + "".join(f"  - {{speed_kmh: {speed_kmh}, road_class: A, seed: {5 + k}}}\n" for k in range(n_passes))
    )
    params = tmp / "params.yaml"
    params.write_text("scour_sim:\n  ros__parameters:\n    realtime_factor: 0.0\n")
    result = run_graph(
        RunOptions(scenario, params, domain_id=88, log_dir=tmp / "logs", stats_dir=tmp / "stats")
    )
    if result.failed or result.first_block_wall is None or result.last_window_wall is None:
        return {"available": True, "failed": result.failed, "logs": str(tmp / "logs")}
    simulated = (
        n_passes
        * Pass(
            PassSpec(speed_kmh=speed_kmh, road_class="A", seed=5), sim=SimulationConfig(free_vibration_s=33.0)
        ).duration_s
    )
    wall = result.last_window_wall - result.first_block_wall
    stats = result.stats
    raw = [f"/bridge/raw/{s}" for s in SENSOR_NAMES]
    published = sum(stats["scour_sim"]["published"][t] for t in raw)
    received = sum(stats["scour_locator"]["received"].get(t.replace("raw", "sensor"), 0) for t in raw)
    sensor_received = sum(stats[f"scour_sensor_{t[-2:]}"]["received"].get(t, 0) for t in raw)
    return {
        "available": True,
        "simulated_s": simulated,
        "wall_s": wall,
        "passes": n_passes,
        "realtime_factor": simulated / wall,
        "highest_lossless_pace_x": simulated / wall if published == received == sensor_received else None,
        "blocks_published": published,
        "blocks_lost": (published - received) + (published - sensor_received),
        "cpu_s_per_node": result.cpu_s,
        "launch_overhead_s": result.wall_s - wall,  # process start-up before data flows, and the stop
    }


def bench_stream_graph(duration_s: float = 600.0, vehicles_per_hour: float = 300.0) -> dict[str, Any]:
    """A traffic stream end to end through every node and the recorder, unpaced (back-pressure
    holds the sim to what the graph takes): its real-time factor, and every message each node
    published against what its consumers took and what the bag holds (lost must be 0)."""
    import tempfile

    missing = _ros_missing()
    if missing is not None:
        return missing
    from msgs_schema import contract
    from scourwatch.bag.rosbag2 import info as bag_info
    from scourwatch.graph.launch import run_graph
    from scourwatch.graph.nodes import RunOptions
    from scourwatch.graph.soak import published_totals

    tmp = Path(tempfile.mkdtemp(prefix="scourwatch-bench-stream-"))
    scenario = tmp / "stream.yaml"
    scenario.write_text(
        f"seed: 5\ntraffic: {{duration_s: {duration_s}, vehicles_per_hour: {vehicles_per_hour}, seed: 5}}\n"
        "baseline_windows: 5\nnoise_density_ug: 1.0\n"
    )
    params = tmp / "params.yaml"
    params.write_text("scour_sim:\n  ros__parameters:\n    realtime_factor: 0.0\n")
    bag = tmp / "bag"
    result = run_graph(
        RunOptions(scenario, params, domain_id=87, log_dir=tmp / "logs", stats_dir=tmp / "stats", bag=bag)
    )
    if result.failed or result.first_block_wall is None or result.stream_told_s < 0:
        return {"available": True, "failed": result.failed, "logs": str(tmp / "logs")}
    wall = result.stream_told_wall - result.first_block_wall
    stats = result.stats
    raw = [contract.raw(s).name for s in SENSOR_NAMES]
    published = sum(stats["scour_sim"]["published"][t] for t in raw)
    sensors = sum(stats[f"scour_sensor_{t[-2:]}"]["received"].get(t, 0) for t in raw)
    locator = sum(stats["scour_locator"]["received"].get(contract.sensor(t[-2:]).name, 0) for t in raw)
    episodes = sum(
        stats[f"scour_sensor_{s}"]["published"].get(contract.episodes(s).name, 0) for s in SENSOR_NAMES
    )
    episodes_in = sum(
        stats["scour_locator"]["received"].get(contract.episodes(s).name, 0) for s in SENSOR_NAMES
    )
    recorded = {t.name: t.count for t in bag_info(bag).topics}
    missing = {
        t: n - recorded.get(t, 0)
        for t, n in published_totals(stats).items()
        if t != contract.DIAGNOSTICS.name
        and t not in contract.unrecorded_topics()
        and recorded.get(t, 0) != n
    }
    return {
        "available": True,
        "stream_s": duration_s,
        "vehicles_per_hour": vehicles_per_hour,
        "vehicles": stats["scour_sim"]["published"].get(contract.VEHICLE_TRUTH.name, 0),
        "told_s": result.stream_told_s,
        "wall_s": wall,
        "realtime_factor": result.stream_told_s / wall if wall > 0 else None,
        "blocks_published": published,
        "messages_lost": (published - sensors)
        + (published - locator)
        + (episodes - episodes_in)
        + sum(max(0, n) for n in missing.values()),
        "bag_mismatch": missing,
        "windows": result.stream_status,
        "cpu_s_per_node": result.cpu_s,
    }


def bench_campaign(days: int, windows_per_day: int = 8) -> dict[str, Any]:
    """Issue 14's campaign on the continental site from 1 April (a winter inside): its cost per
    simulated day on every core, split into the departure library, identification and decisions."""
    from scour_sim_node.site import SiteConfig
    from scourwatch.studies.campaign import CampaignConfig, run_campaign
    from scourwatch.studies.campaign_results import results_json

    cfg = CampaignConfig(
        SiteConfig.from_yaml(Path(__file__).resolve().parents[1] / "sites" / "continental.yaml"),
        days=days,
        seed=7,
        start_day_of_year=90.0,
        windows_per_day=windows_per_day,
        train_days=min(28.0, days / 2),
    )
    t0 = time.perf_counter()
    run = run_campaign(cfg)
    wall = time.perf_counter() - t0
    res = results_json(run)
    timing = run["timing_s"]
    return {
        "days": days,
        "windows_per_day": windows_per_day,
        "windows": res["windows_used"],
        "cores": os.cpu_count(),
        "wall_s": wall,
        "s_per_simulated_day": wall / days,
        "library_s": timing["library"],
        "identification_s": timing["identification"],
        "decisions_s": wall - timing["library"] - timing["identification"],
        "wall_s_365_days": wall / days * 365 if days < 365 else wall,
        "target_s_365_days": 360.0,
        "false_alarms": res["false_alarms"],
    }


def bench_stream(duration_s: float = 300.0, vehicles_per_hour: float = 300.0) -> dict[str, Any]:
    """Issue 15's stream: ``duration_s`` of mixed traffic (80 % cars, 10 % truck2, 10 % truck5)
    coupled to the full-order bridge, on one core; real-time factor after a warm-up (JIT)."""
    from threadpoolctl import threadpool_limits

    from scour_sim_node.road import generate_profile
    from scour_sim_node.stream import Stream
    from scour_sim_node.traffic import TrafficConfig, vehicles

    traffic = TrafficConfig(duration_s=duration_s, vehicles_per_hour=(vehicles_per_hour,), seed=3,
                            min_headway_s=0.5, speed_kmh=(30.0, 60.0))  # fmt: skip
    sim = SimulationConfig(approach_m=20.0)
    road = generate_profile("A", -sim.approach_m - 30.0, 200.0, np.random.default_rng(3))
    fleet = vehicles(traffic)
    with threadpool_limits(1):
        Stream(fleet[:2], 5.0, road, sim=sim).run()  # warm-up: compile / load the kernel
        stream = Stream(fleet, duration_s, road, sim=sim)
        t0 = time.perf_counter()
        out = stream.run()
        wall = time.perf_counter() - t0
    coupled = out.vbi_iterations[out.vbi_iterations > 0]
    L = stream.dyn.deck_length_m
    on_deck = [sum(v.enters_s <= t <= v.leaves_s(L) for v in fleet) for t in np.arange(0, duration_s, 0.5)]
    return {
        "simulated_s": duration_s,
        "vehicles_per_hour": vehicles_per_hour,
        "vehicles": len(fleet),
        "max_vehicles_on_deck": int(max(on_deck)),
        "share_of_time_deck_loaded": float(np.mean(out.axles_on_deck > 0)),
        "wall_s": wall,
        "realtime_factor": duration_s / wall,
        "target_realtime_factor": 20.0,
        "mean_vbi_iterations": float(coupled.mean()) if coupled.size else 0.0,
        "unconverged_steps": stream.unconverged_steps,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/bench/results.json")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--opensees-steps", type=int, default=3000)
    ap.add_argument("--campaign-days", type=int, default=365, help="0: skip the campaign bench")
    ap.add_argument("--stream-s", type=float, default=300.0, help="0: skip the traffic-stream bench")
    ap.add_argument(
        "--stream-graph-s", type=float, default=600.0, help="0: skip the stream-through-the-graph bench"
    )
    args = ap.parse_args()

    rows = [bench_vbi(s, args.repeats) for s in (30.0, 60.0, 100.0)]
    crossing = bench_vbi(30.0, args.repeats, crossing_only=True)
    ops = bench_opensees(30.0, args.opensees_steps)
    graph = bench_graph()
    campaign = bench_campaign(args.campaign_days) if args.campaign_days > 0 else {"skipped": True}
    stream = bench_stream(args.stream_s) if args.stream_s > 0 else {"skipped": True}
    stream_graph = bench_stream_graph(args.stream_graph_s) if args.stream_graph_s > 0 else {"skipped": True}
    bridges = bench_bridges()
    main_row = rows[0]
    results: dict[str, Any] = {
        "vbi_realtime_factor": main_row["realtime_factor"],
        "step_us": main_row["step_us"],
        "mean_vbi_iterations": main_row["mean_vbi_iterations"],
        "vbi_passes": rows,
        "vbi_crossing_only": crossing,
        "coupled_step_speedup_vs_opensees": (
            ops["step_us"] / crossing["step_us"] if ops.get("step_us") else None
        ),
        "opensees": ops,
        "opensees_realtime_factor": ops.get("realtime_factor"),
        "speedup_vs_opensees": (
            main_row["realtime_factor"] / ops["realtime_factor"] if ops.get("realtime_factor") else None
        ),
        "graph": graph,
        "graph_realtime_factor": graph.get("realtime_factor"),
        "graph_blocks_lost": graph.get("blocks_lost"),
        "graph_highest_lossless_pace_x": graph.get("highest_lossless_pace_x"),
        "campaign": campaign,
        "campaign_s_per_simulated_day": campaign.get("s_per_simulated_day"),
        "stream": stream,
        "stream_realtime_factor": stream.get("realtime_factor"),
        "stream_graph": stream_graph,
        "stream_graph_realtime_factor": stream_graph.get("realtime_factor"),
        "stream_graph_messages_lost": stream_graph.get("messages_lost"),
        "bridges": bridges,
        "machine": machine(),
        "commit": code_version(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2))
    print_vbi(results)
    print_graph_and_studies(results)
    print(f"wrote {args.out}")
    return 0


def print_vbi(results: dict[str, Any]) -> None:
    """The VBI passes against OpenSeesPy, as a table."""
    rows, crossing, ops = results["vbi_passes"], results["vbi_crossing_only"], results["opensees"]
    main_row = rows[0]

    print(f"{'run':<34}{'sim s':>8}{'wall s':>9}{'× real time':>13}{'µs/step':>10}{'VBI it.':>9}")
    for r in rows:
        print(
            f"{'scourwatch VBI ' + str(int(r['speed_kmh'])) + ' km/h, class A':<34}{r['simulated_s']:>8.1f}"
            f"{r['wall_s']:>9.3f}{r['realtime_factor']:>13.0f}{r['step_us']:>10.2f}{r['mean_vbi_iterations']:>9.2f}"
        )
    r = crossing
    print(
        f"{'scourwatch VBI crossing only, 30':<34}{r['simulated_s']:>8.1f}"
        f"{r['wall_s']:>9.3f}{r['realtime_factor']:>13.0f}{r['step_us']:>10.2f}{r['mean_vbi_iterations']:>9.2f}"
    )
    if ops.get("realtime_factor"):
        print(
            f"{'OpenSeesPy moving force (' + str(ops['integrator']) + ')':<34}{ops['simulated_s']:>8.1f}"
            f"{ops['wall_s']:>9.3f}{ops['realtime_factor']:>13.1f}{ops['step_us']:>10.1f}{'-':>9}"
        )
        print(f"speed-up vs OpenSeesPy, whole 30 km/h pass: {results['speedup_vs_opensees']:.0f}×")
        print(f"speed-up vs OpenSeesPy, per coupled step: {results['coupled_step_speedup_vs_opensees']:.0f}×")
    else:
        print(f"OpenSeesPy: {ops.get('reason', ops)}")
    print(f"setup per scour state (assembly + full eigen + operators): {main_row['setup_s']:.3f} s")


def print_graph_and_studies(results: dict[str, Any]) -> None:
    """The graph, the campaign and the streams, a line each."""
    graph, campaign = results["graph"], results["campaign"]
    stream, stream_graph = results["stream"], results["stream_graph"]
    if graph.get("realtime_factor"):
        cpu = ", ".join(f"{k} {v:.1f} s" for k, v in graph["cpu_s_per_node"].items())  # type: ignore[union-attr]
        print(
            f"graph, {graph['passes']} unpaced 30 km/h passes through every node (back-pressure: the highest "
            f"lossless pace): {graph['simulated_s']:.1f} s simulated in "
            f"{graph['wall_s']:.2f} s = {graph['realtime_factor']:.0f}× real time, "
            f"{graph['blocks_lost']} of {graph['blocks_published']} blocks lost; CPU: {cpu}"
        )
    else:
        print(f"graph: not measured ({graph})")
    if campaign.get("wall_s"):
        print(
            f"campaign, {campaign['days']} days × {campaign['windows_per_day']} windows"
            f" on {campaign['cores']} cores:"
            f" {campaign['wall_s']:.0f} s = {campaign['s_per_simulated_day']:.2f} s per simulated day"
            f" (library {campaign['library_s']:.0f} s, identification {campaign['identification_s']:.0f} s,"
            f" decisions {campaign['decisions_s']:.0f} s); a year {campaign['wall_s_365_days']:.0f} s"
            f" (target ≤ {campaign['target_s_365_days']:.0f} s)"
        )
    if stream.get("wall_s"):
        print(
            f"stream, {stream['vehicles_per_hour']:.0f} vehicles/h ({stream['vehicles']} vehicles, up to"
            f" {stream['max_vehicles_on_deck']} on the deck) on one core: {stream['simulated_s']:.0f} s in"
            f" {stream['wall_s']:.1f} s = {stream['realtime_factor']:.1f}× real time"
            f" (target ≥ {stream['target_realtime_factor']:.0f}×)"
        )
    if stream_graph.get("wall_s"):
        sg = stream_graph
        print(
            f"stream through the graph, {sg['vehicles_per_hour']:.0f} vehicles/h, unpaced, recorded:"
            f" {sg['told_s']:.0f} s told in {sg['wall_s']:.1f} s = {sg['realtime_factor']:.1f}× real time,"
            f" {sg['messages_lost']} messages lost of {sg['blocks_published']} raw blocks and their followers"
        )
    elif not stream_graph.get("skipped"):
        print(f"stream through the graph: not measured ({stream_graph})")
    for b in results.get("bridges", []):
        print(
            f"bridge {b['bridge']} (spans {' + '.join(f'{x:g}' for x in b['spans_m'])} m, {b['dof_active']}"
            f" active DOFs): a 60 km/h pass {b['realtime_factor']:.0f}× real time (target ≥ 100×),"
            f" one scour state's eigen-solution {b['eigen_solution_s']:.2f} s (target ≤ 0.5 s)"
        )


if __name__ == "__main__":
    sys.exit(main())

"""From the node's parameters to the pure objects it runs: the locator with its saved baseline and
trained compensation (pyOMA2's setup layer: parameters in, algorithms wired). No ROS."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from bridge_model.bridge_file import load_bridge
from bridge_model.config import BridgeConfig
from bridge_model.fem.bridge import assemble
from bridge_model.fem.modes import summarise
from locator_node.baseline import Baseline
from locator_node.bridge_plan import plan_for
from locator_node.compensate import Compensation
from locator_node.locate import Locator, LocatorConfig

__all__ = ["locator_from_params"]


def locator_from_params(v: dict[str, Any]) -> tuple[Locator, str]:
    """The locator of ``scour_locator``'s parameters ``v``, and the file its baseline (and trained
    compensation) was loaded from ("" when it learns one)."""
    baseline = None
    bfile = v["baseline_file"]
    if bfile and Path(bfile).exists():
        baseline = Baseline.load(bfile)
    compensation = None
    if v["compensation"] != "none":
        saved = baseline.compensation if baseline is not None else None
        compensation = (
            Compensation.from_json(saved, v["compensation"]) if saved else Compensation(v["compensation"])
        )
    config = LocatorConfig(
        baseline_passes=v["baseline_passes"],
        false_alarm_rate=v["false_alarm_rate"],
        persist=v["persist"],
        method=v["method"],
        location_log10_odds=v["location_log10_odds"],
    )
    if v["bridge_file"]:  # another bridge: its plan (local modes, shapes) from its model
        if compensation is not None:
            raise ValueError("scour_locator.compensation: a bridge file's locator is not compensated (yet)")
        plan = plan_for(load_bridge(v["bridge_file"]))
        locator = Locator(plan.reference_hz(), config, baseline, bridge=plan)
        return locator, bfile if baseline else ""
    reference = summarise(assemble(BridgeConfig())).frequencies_hz
    return Locator(reference, config, baseline, compensation=compensation), bfile if baseline else ""

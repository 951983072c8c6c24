"""The reference pass that gives an SNR its meaning (sensor_nodes.noise states the definition).

Only the world can compute it (it simulates the bridge); the launcher and the study hand the
result to the sensors, which never run the simulator themselves.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bridge_model.config import BridgeConfig
from scour_sim_node.config import PassSpec, SimulationConfig
from scour_sim_node.vbi import Pass

REFERENCE_PASS = PassSpec(speed_kmh=30.0, road_class="A", seed=0)
"""30 km/h, class A road, healthy bridge, seed 0."""


@lru_cache(maxsize=4)
def reference_power(
    sim: SimulationConfig | None = None, bridge: BridgeConfig | None = None
) -> dict[str, float]:
    """Mean-square acceleration (m²/s⁴) per sensor over the reference pass's free-vibration window."""
    sim = sim or SimulationConfig()
    r = Pass(REFERENCE_PASS, bridge=bridge, sim=sim).run()
    i0 = int(np.ceil(r.departure_time / sim.dt))
    n = round(min(32.0, sim.free_vibration_s) / sim.dt)
    window = r.accel[i0 : i0 + n]
    return {s.name: float(np.mean(window[:, j] ** 2)) for j, s in enumerate(sim.sensors)}

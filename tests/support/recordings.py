"""A field recording made the way an outside logger would: the simulator's passes of a scenario,
separated by quiet, with the accelerometer's white noise added here by numpy (no project sensor
code), optionally resampled to a lower rate — the samples the importer tests write to files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.signal

from scour_sim_node.vbi import Pass
from scour_sim_node.world import World

G = 9.80665


def simulate_clean(scenario: Path, quiet_s: float = 20.0) -> tuple[np.ndarray, list[float], float]:
    """The noiseless world at the simulator's rate: (accelerations n × sensors, each pass's start
    in s, the rate): quiet, pass, quiet, pass, … quiet."""
    world = World.from_yaml(scenario)
    fs = 1.0 / world.dt
    quiet = np.zeros((round(quiet_s * fs), len(world.sensors)))
    parts, starts, n = [quiet], [], quiet.shape[0]
    for spec in world.passes:
        starts.append(n / fs)
        accel = Pass(spec, bridge=world.bridge(), sim=world.simulation).run().accel
        parts += [accel, quiet]
        n += accel.shape[0] + quiet.shape[0]
    return np.concatenate(parts), starts, fs


def simulate_recording(
    clean: np.ndarray, fs: float, density_ug: float, rate_hz: float = 1000.0, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """(t in s from 0, accelerations in m/s²): the clean world as a logger at ``rate_hz`` records
    it, with white noise of ``density_ug`` µg/√Hz."""
    if rate_hz != fs:
        factor = round(fs / rate_hz)
        clean = scipy.signal.decimate(clean, factor, ftype="fir", axis=0, zero_phase=True)
    sigma = density_ug * 1e-6 * G * np.sqrt(rate_hz / 2)  # one-sided white density → σ at rate_hz
    noisy = clean + sigma * np.random.default_rng(seed).standard_normal(clean.shape)
    return np.arange(noisy.shape[0]) / rate_hz, noisy


# -- the recording written as an outside logger writes it (numpy, obspy, pyuff, npTDMS) ------------

START = "2026-03-01T12:00:00"
"""The dated files' first sample (UTC)."""


def write_csv(path: Path, t: np.ndarray, accel: np.ndarray, names: list[str], unit: str = "m/s2") -> Path:
    header = ",".join(["t", *(f"{n} [{unit}]" for n in names)])
    np.savetxt(path, np.column_stack([t, accel]), delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def write_mseed(path: Path, rate_hz: float, accel: np.ndarray, names: list[str]) -> Path:
    from obspy import Stream, Trace, UTCDateTime

    traces = [
        Trace(
            data=np.ascontiguousarray(accel[:, j], dtype=np.float64),
            header={
                "network": "XB",
                "station": n,
                "location": "",
                "channel": "HNX",
                "sampling_rate": rate_hz,
                "starttime": UTCDateTime(START),
            },
        )
        for j, n in enumerate(names)
    ]
    Stream(traces).write(str(path), format="MSEED", encoding="FLOAT64")
    return path


def write_uff(path: Path, rate_hz: float, accel: np.ndarray, names: list[str], unit: str = "m/s2") -> Path:
    import pyuff

    x = np.arange(accel.shape[0]) / rate_hz
    sets = [
        pyuff.prepare_58(
            binary=1,
            func_type=1,
            rsp_node=j + 1,
            rsp_dir=1,
            ref_node=0,
            ref_dir=0,
            id1=n,
            data=np.ascontiguousarray(accel[:, j]),
            x=x,
            abscissa_spacing=1,
            abscissa_spec_data_type=17,
            abscissa_axis_units_lab="s",
            ordinate_spec_data_type=12,
            ordinate_axis_units_lab=unit,
            orddenom_spec_data_type=0,
            z_axis_spec_data_type=0,
        )
        for j, n in enumerate(names)
    ]
    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=True)
    return path


def write_tdms(path: Path, rate_hz: float, accel: np.ndarray, names: list[str], unit: str = "m/s2") -> Path:
    from nptdms import ChannelObject, TdmsWriter

    props = {"wf_increment": 1.0 / rate_hz, "wf_start_time": np.datetime64(START), "unit_string": unit}
    with TdmsWriter(str(path)) as w:
        w.write_segment(
            [ChannelObject("accel", n, np.ascontiguousarray(accel[:, j]), props) for j, n in enumerate(names)]
        )
    return path

"""Vehicle–bridge interaction pass: physics checks against independent computations."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from bridge_model.config import BridgeConfig, ScourState
from bridge_model.fem.bridge import UX, UY, assemble
from bridge_model.fem.modes import summarise
from scour_sim_node.config import PassSpec, SimulationConfig
from scour_sim_node.integrate import DirectStepper, Scheme, modal_operator, sdof_period_ratio
from scour_sim_node.vbi import Pass, bridge_dynamics, free_vibration

CFG = BridgeConfig()
SENSOR_MODE = {"S1": "M4", "S2": "M1", "S3": "M5", "S4": "M6"}
CASES = {
    "zero": ScourState(),
    "A": ScourState(lhs=5.0),
    "B": ScourState(pier=5.0),
    "C": ScourState(rhs=5.0),
    "D": ScourState(5.0, 5.0, 5.0),
}


def deck_shape_vector(model, x: float) -> np.ndarray:
    """Hermite shape functions of the deck element under x, as a vector over the active DOFs."""
    h = CFG.mesh.element_m
    n_el = round(CFG.geometry.deck_length_m / h)
    e = min(int(x / h), n_el - 1)
    xi = (x - e * h) / h
    N = [1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, h * (xi**3 - xi**2)]
    v = np.zeros(model.dof_active)
    for node, (a, b) in ((e, (N[0], N[1])), (e + 1, (N[2], N[3]))):
        v[model.dof(node, UY)] += a
        v[model.dof(node, 2)] += b
    return v


def test_quasi_static_crossing_matches_static_solution():
    sim = SimulationConfig(approach_m=1.0, free_vibration_s=0.0)
    p = Pass(PassSpec(speed_kmh=1.0, road_class="smooth"), sim=sim)
    r = p.run()
    model = p.dyn.model
    K = model.K.tocsc()
    lu = spla.splu(K)
    sensors = [model.dof(n, UX) for n in p.dyn.sensor_nodes]
    # Instants long after each axle's entry impulse has decayed (M1: τ ≈ 5.6 s), both axles on.
    rear = r.axle_x[:, 1]
    idx = np.flatnonzero((rear > 12.0) & (rear < 44.0))[::4000]
    assert len(idx) >= 20
    worst_w, worst_s = 0.0, 0.0
    for i in idx:
        F = np.zeros(model.dof_active)
        for axle in (0, 1):
            F -= p.vehicle.static_axle_loads[axle] * deck_shape_vector(model, r.axle_x[i, axle])
        u = lu.solve(F)
        w_static = np.array([deck_shape_vector(model, r.axle_x[i, a]) @ u for a in (0, 1)])
        worst_w = max(worst_w, np.abs(r.deck_deflection[i] - w_static).max() / np.abs(w_static).max())
        worst_s = max(worst_s, np.abs(r.disp[i] - u[sensors]).max() / np.abs(u[sensors]).max())
    assert worst_w < 0.01, worst_w
    assert worst_s < 0.01, worst_s


@pytest.fixture(scope="module")
def free_windows():
    """32 s of free vibration after the rear axle leaves, smooth road, 60 km/h, per case."""
    out = {}
    for key, scour in CASES.items():
        r = Pass(PassSpec(speed_kmh=60.0, road_class="smooth", scour=scour)).run()
        i0 = int(np.ceil(r.departure_time / 1e-3))
        out[key] = (r.accel[i0 : i0 + 32000], summarise(assemble(CFG, scour)))
    return out


@pytest.mark.parametrize("case", list(CASES))
def test_free_vibration_spectrum_at_s2_peaks_at_m1_within_one_bin(free_windows, case):
    x, s = free_windows[case]
    spec = np.abs(np.fft.rfft(x[:, 1]))
    f = np.fft.rfftfreq(len(x), 1e-3)
    assert abs(f[1 + np.argmax(spec[1:])] - s.frequencies_hz["M1"]) <= 1 / 32


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("sensor", ["S1", "S3", "S4"])
def test_free_vibration_local_modes_show_at_their_sensor(free_windows, case, sensor):
    """Each local mode is a spectral peak at its sensor, within its own half-power bandwidth.

    A plain-FFT peak of a mode this damped (ζ 3.6–4.7 %, half-power bandwidth 28–48 bins of
    1/32 Hz) is pushed 1–3 bins off by the neighbouring modes' tails (see the closing note of the
    VBI issue); sub-bin identification is the locator's job.
    """
    x, s = free_windows[case]
    j = int(sensor[1]) - 1
    spec = np.abs(np.fft.rfft(x[:, j]))
    f = np.fft.rfftfreq(len(x), 1e-3)
    fm = s.frequencies_hz[SENSOR_MODE[sensor]]
    peaks = np.flatnonzero((spec[1:-1] > spec[:-2]) & (spec[1:-1] > spec[2:])) + 1
    nearest = f[peaks[np.argmin(np.abs(f[peaks] - fm))]]
    assert abs(nearest - fm) <= 3.5 / 32, (nearest, fm)


@pytest.mark.parametrize("mode", ["M1", "M2", "M3", "M4", "M5", "M6"])
def test_integrator_frequency_from_free_decay(mode):
    """Identify the frequency of a free decay started in one mode (exact 2nd-order linear prediction)."""
    errors = []
    for dt in (1e-3, 5e-4):
        dyn = bridge_dynamics(CFG, ScourState(), SimulationConfig(dt=dt))
        s = summarise(dyn.model)
        k = s.index[mode]
        q0 = np.zeros(dyn.omega.size)
        q0[k] = 1e-3
        _, disp = free_vibration(dyn, q0, int(4.0 / dt), dt)
        x = disp[20:, int(np.argmax(np.abs(dyn.phi_sensor[:, k])))]
        coef, *_ = np.linalg.lstsq(np.column_stack([x[1:-1], x[:-2]]), x[2:], rcond=None)
        poles = np.log(np.roots([1.0, -coef[0], -coef[1]]).astype(complex)) / dt
        f_id = np.abs(poles[0]) / (2 * np.pi)
        errors.append(abs(f_id / s.frequencies_hz[mode] - 1))
    assert errors[0] < 3e-3
    assert errors[1] < errors[0] / 3  # second order: halving Δt cuts the period error ~4×


def test_vbi_matters_and_converges():
    spec = PassSpec(speed_kmh=60.0, road_class="A", seed=5)
    loose = Pass(spec).run()
    tight = Pass(spec, sim=SimulationConfig(vbi_tolerance=0.001)).run()
    on = (loose.axle_x[:, 1] >= 0) & (loose.axle_x[:, 0] <= 50)
    W = Pass(spec).vehicle.static_axle_loads
    # Dynamic tyre forces differ from the static axle loads on a class A road…
    assert np.std(loose.contact_force[on, 1] / W[1]) > 0.01
    # … and a 10× tighter coupling tolerance changes the sensor accelerations by < 1 %.
    diff = np.abs(tight.accel - loose.accel).max(axis=0) / np.abs(loose.accel).max(axis=0)
    assert diff.max() < 0.01, diff
    assert loose.meta["vbi_unconverged_steps"] == 0


def test_full_order_modal_kernel_equals_physical_wilson_theta():
    """The modal kernel against an independent physical-coordinate Wilson-θ VBI loop (sparse LU)."""
    sim = SimulationConfig(approach_m=1.0, free_vibration_s=0.3, vbi_tolerance=1e-10)
    spec = PassSpec(speed_kmh=100.0, road_class="B", seed=2, scour=ScourState(pier=1.5))
    p = Pass(spec, sim=sim)
    r = p.run()

    dyn, model, veh = p.dyn, p.dyn.model, p.vehicle
    M, K = model.M.tocsc(), model.K.tocsc()
    C = dyn.alpha * M + dyn.beta * K
    scheme = Scheme.make("wilson", sim.dt, sim.theta)
    bridge = DirectStepper(M, C, K, scheme)
    truck = DirectStepper(veh.M, veh.C, veh.K, scheme)
    n = model.dof_active
    u, v, a = np.zeros(n), np.zeros(n), np.zeros(n)
    F0 = np.zeros(n)
    deck_uy = [model.dof(k, UY) for k in range(101)]
    sensors = [model.dof(k, UX) for k in dyn.sensor_nodes]
    x_ax = -sim.approach_m + veh.axle_offsets
    r0 = p.road.height(x_ax)
    z = np.linalg.solve(veh.K, veh.road_force(r0))
    zv, za = np.zeros(4), np.zeros(4)
    fv0 = veh.road_force(r0)
    contact = veh.contact_forces(z[2:], r0)
    acc = [np.zeros(len(sensors))]
    for step in range(p.n_samples - 1):
        t1 = (step + 1) * sim.dt  # same rounding as the kernel: t first, then x = x0 + v·t
        x_ax = (-sim.approach_m + spec.speed_m_per_s * t1) + veh.axle_offsets
        road = p.road.height(x_ax)
        on = (x_ax >= 0) & (x_ax <= 50)
        Ns = [deck_shape_vector(model, x) if o else np.zeros(n) for x, o in zip(x_ax, on, strict=True)]
        w = np.zeros(2)
        if on.any():
            P = np.where(on, contact, 0.0)
            F1 = -(P[0] * Ns[0] + P[1] * Ns[1])
            un, vn, an = bridge.step(u, v, a, F0, F1)
            U = un[deck_uy]
            w = np.array([Ns[0] @ un, Ns[1] @ un])
            while True:
                rr = road + w
                fv1 = veh.road_force(rr)
                zn, zvn, zan = truck.step(z, zv, za, fv0, fv1)
                P = np.where(on, veh.contact_forces(zn[2:], rr), 0.0)
                F1 = -(P[0] * Ns[0] + P[1] * Ns[1])
                un, vn, an = bridge.step(u, v, a, F0, F1)
                dU = un[deck_uy] - U
                U = un[deck_uy]
                w = np.array([Ns[0] @ un, Ns[1] @ un])
                if np.abs(dU).max() <= sim.vbi_tolerance * np.abs(U).max() + 1e-12:
                    break
        else:
            fv1 = veh.road_force(road)
            zn, zvn, zan = truck.step(z, zv, za, fv0, fv1)
            F1 = np.zeros(n)
            un, vn, an = bridge.step(u, v, a, F0, F1)
        z, zv, za, fv0 = zn, zvn, zan, fv1
        contact = veh.contact_forces(z[2:], road + np.where(on, w, 0.0))
        u, v, a, F0 = un, vn, an, F1
        acc.append(a[sensors])
    acc = np.array(acc)
    scale = np.abs(acc).max(axis=0)
    np.testing.assert_allclose(r.accel / scale, acc / scale, rtol=0, atol=1e-7)


def test_same_seed_same_pass_and_any_block_size():
    spec = PassSpec(speed_kmh=100.0, road_class="C", seed=11)
    sim = SimulationConfig(free_vibration_s=2.0)
    whole = Pass(spec, sim=sim).run()
    again = Pass(spec, sim=sim).run()
    assert np.array_equal(whole.accel, again.accel) and np.array_equal(
        whole.contact_force, again.contact_force
    )
    for size in (1, 997, 5000):
        blocks = list(Pass(spec, sim=sim).blocks(size))
        assert all(len(b) == size for b in blocks[:-1]) and 0 < len(blocks[-1]) <= size
        assert [b.start for b in blocks] == list(range(0, whole.t.size, size))
        assert np.array_equal(np.concatenate([b.accel for b in blocks]), whole.accel)
    other = Pass(PassSpec(speed_kmh=100.0, road_class="C", seed=12), sim=sim).run()
    assert not np.array_equal(other.accel, whole.accel)


def test_newmark_cross_check_agrees_with_wilson():
    spec = PassSpec(speed_kmh=60.0, road_class="A", seed=3)
    w = Pass(spec, sim=SimulationConfig(free_vibration_s=4.0)).run()
    nm = Pass(spec, sim=SimulationConfig(free_vibration_s=4.0, integrator="newmark")).run()
    # Sway displacement at the pier head (M1-dominated) agrees closely between the schemes.
    d = np.abs(w.disp[:, 1] - nm.disp[:, 1]).max() / np.abs(w.disp[:, 1]).max()
    assert d < 0.02, d


def test_pass_timing_and_metadata():
    p = Pass(PassSpec(speed_kmh=36.0, road_class="A", seed=0), sim=SimulationConfig(free_vibration_s=1.0))
    r = p.run()
    v = 10.0
    assert r.departure_time == pytest.approx((100.0 + 50.0 + 5.5) / v)
    assert r.t[-1] >= r.departure_time + 1.0 - 1e-9
    assert r.meta["dof_total"] == 861 and r.meta["sample_rate_hz"] == 1000.0
    # The rear axle is on the deck exactly between its entry and exit times.
    on = (r.axle_x[:, 1] >= 0) & (r.axle_x[:, 1] <= 50)
    assert r.t[on][0] == pytest.approx(r.meta["rear_enters_s"], abs=1e-3)
    assert r.t[on][-1] == pytest.approx(r.departure_time, abs=1e-3)
    # After departure nothing loads the deck.
    assert np.all(r.deck_deflection[r.t > r.departure_time + 1e-3] == 0)


def test_operator_of_modal_and_direct_schemes_agree():
    w = np.array([9.0, 77.0])
    z = np.array([0.02, 0.036])
    for name in ("wilson", "newmark"):
        sch = Scheme.make(name, 1e-3)
        A, B0, B1 = modal_operator(w, z, sch)
        d = DirectStepper(np.eye(2), np.diag(2 * z * w), np.diag(w**2), sch)
        Ad, B0d, B1d = d.operator()
        for k in range(2):
            idx = [k, 2 + k, 4 + k]
            np.testing.assert_allclose(A[k], Ad[np.ix_(idx, idx)], atol=1e-12)
            np.testing.assert_allclose(B0[k], B0d[idx, k], atol=1e-15)
            np.testing.assert_allclose(B1[k], B1d[idx, k], atol=1e-15)


@pytest.mark.parametrize(("dt", "spec_ratio"), [(0.005, 0.960), (0.002, 0.993), (0.001, 0.998)])
def test_wilson_theta_period_error_is_the_spec_s(dt, spec_ratio):
    """SPEC §3: Wilson-θ (θ = 1.4) at 16 Hz gives frequency ratios 0.960 / 0.993 / 0.998 at
    Δt = 5 / 2 / 1 ms (measured there on a frame model); one undamped mode, to the SPEC's 3 digits."""
    ratio = sdof_period_ratio(2 * np.pi * 16.0, 0.0, Scheme.make("wilson", dt, 1.4))
    assert ratio == pytest.approx(spec_ratio, abs=6e-4)

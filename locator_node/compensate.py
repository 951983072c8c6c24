"""Telling the seasons from scour: each tracked frequency learnt as a function of what the locator
measures (its own thermometers), and the alarm on what that function does not explain.

On a real bridge a frequency moves with the temperature of its concrete (E(T)) by more than small
scour moves it, and with frozen ground by far more (SPEC §9). Two models are offered, compared by
the campaign on the same windows (``scourwatch campaign``):

* ``hinge-lag`` — per mode, f² = a + b₁·T_τ₁ [+ b₂·T_τ₂] + c·min(T_τ, 0): linear in the deck
  temperature seen through one or two first-order lags (the concrete's core follows its surface,
  which the thermometer reads, by hours), with a hinge at freezing where the training saw the
  cold (else c = 0); the lags are chosen from ``LAGS_H`` by the training fit.
* ``pca`` — no temperature at all: the principal components of the training windows' decision
  frequencies (standardised) that carry ≥ ``PCA_VARIANCE`` of their variance are the environment;
  what is left of a window after projecting them out is its residual (Yan et al. 2005's
  linear PCA).

Frozen ground stiffens the abutments' springs (by tens of percent on M4/M5): no model of air
temperature tracks that through a winter's freeze and thaw, so while the locator's own frost
index — freezing degree-days of the measured air against the thawing ones since — says the
ground may be frozen, the alarm is suspended and says so (frost only raises frequencies, so it
cannot raise a false scour alarm; it hides scour). Training skips those windows too.

Scores are Student-t on a healthy bridge like the baseline's (``baseline.Score``): residual over
the training residuals' robust scale (× √(1 + leverage)), never below the window's own σ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from locator_node.baseline import Score

LAGS_H: tuple[float, ...] = (0.0, 2.0, 4.0, 8.0, 12.0, 16.0, 24.0, 36.0)
"""Lags of the deck thermometer tried by ``hinge-lag`` (0: the reading itself)."""
PCA_VARIANCE = 0.95
MODELS = ("hinge-lag", "pca", "none")
"""``none``: the plain baseline (mean and scatter of the training windows), for comparison."""
HINGE_MIN_SHARE = 0.1
"""The freezing hinge is fitted only if this share of the training windows had T_τ < 0 °C."""
THAW_RATIO = 0.5
"""The ground is taken as thawed once the thawing index (degree-days above 0 °C since the frost
began, paid back day for day by later freezing days: the thawed top refreezes first) reaches this
share of the freezing index. By Stefan's formula a thaw front β_t·√TDD meets a frost front
β·√FDD at TDD = (β/β_t)²·FDD: frozen ground thaws from below too, so β_t > β (the shipped sites'
0.04 and 0.06 m/√(°C·day) give 0.44); 0.5 is a little more cautious. (A single index paid back
twice by warm days but raised again by every cold day let the alarm back in mid-thaw after a
winter of freeze–thaw cycles: campaign seed 303, a frozen layer still 0.33–0.37 m down.)"""
SITE_COMPENSATION = "hinge-lag"
SITE_FALSE_ALARM_RATE = 1e-6
SITE_PERSIST = 2
"""The compensated locator's alarm (``scourwatch campaign``'s defaults, a site scenario's in the
graph): per window beyond the 1e-6 threshold, two windows in a row (see ``CampaignConfig``)."""
THAW_MARGIN_DAYS = 2.0
"""The alarm stays suspended this long after the frost index returns to 0 (the thaw's tail)."""


class ReadingPairs:
    """Thermometer readings as they arrive (air and deck on their own topics, each stamped), fed
    to ``Thermometers`` in time order once both of a stamp are in, up to the time a window asks
    for. A reading older than what was already fed is dropped and counted (its EMA has passed)."""

    def __init__(self, names: tuple[str, str] = ("air", "deck")) -> None:
        self.names = names
        self.pending: dict[float, dict[str, float]] = {}
        self.thermometers = Thermometers()
        self.late = 0
        self.received = 0

    def add(self, name: str, time_days: float, value_c: float) -> None:
        if name not in self.names or not math.isfinite(time_days):
            return
        self.received += 1
        last = self.thermometers.last_time_days
        if last is not None and time_days <= last:
            self.late += 1
            return
        self.pending.setdefault(time_days, {})[name] = value_c

    def conditions(self, time_days: float) -> Conditions | None:
        """The conditions at ``time_days``: every complete pair stamped up to then fed first (a
        stamp left with one channel only is passed over once a later pair is fed)."""
        due = sorted(t for t in self.pending if t <= time_days)
        air, deck = self.names
        for t in due:
            r = self.pending.pop(t)
            if air in r and deck in r:
                self.thermometers.add(t, r[air], r[deck])
        last = self.thermometers.last_time_days
        for t in [t for t in self.pending if last is not None and t <= last]:
            del self.pending[t]
        return self.thermometers.conditions(time_days)

    def window_conditions(self, t_start_s: float, max_age_s: float) -> tuple[Conditions | None, str]:
        """The conditions at a window starting ``t_start_s`` (sim time, s), or why there are none
        to decide it with (no reading yet, or the newest older than ``max_age_s``)."""
        c = self.conditions(t_start_s / 86_400.0)
        last = self.thermometers.last_time_days
        if c is None or last is None:
            return None, "no thermometer reading yet (the compensation needs /bridge/temperature/*)"
        age_s = t_start_s - last * 86_400.0
        if age_s > max_age_s:
            return None, f"newest thermometer reading {age_s:.0f} s before the window (> {max_age_s:g} s)"
        return c, ""


@dataclass(frozen=True)
class Conditions:
    """What the locator's thermometers say at one window."""

    time_days: float
    deck_lagged_c: tuple[float, ...]
    """The deck temperature through each lag of ``LAGS_H``, °C."""
    air_c: float
    frost_index_cday: float
    """Freezing degree-days of the measured air not yet paid back by thawing ones, °C·day."""
    days_since_frost: float
    """Days since the frost index was last above 0 (inf: never)."""

    @property
    def frost_possible(self) -> bool:
        return self.frost_index_cday > 0 or self.days_since_frost < THAW_MARGIN_DAYS

    def to_json(self) -> dict[str, Any]:
        return {
            "time_days": self.time_days,
            "deck_lagged_c": list(self.deck_lagged_c),
            "air_c": self.air_c,
            "frost_index_cday": self.frost_index_cday,
            "days_since_frost": self.days_since_frost if math.isfinite(self.days_since_frost) else None,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Conditions:
        lagged = tuple(float(x) for x in d["deck_lagged_c"])
        if len(lagged) != len(LAGS_H):
            raise ValueError(f"deck_lagged_c: {len(lagged)} lags, expected {len(LAGS_H)}")
        since = d.get("days_since_frost")
        return cls(
            float(d["time_days"]),
            lagged,
            float(d["air_c"]),
            float(d["frost_index_cday"]),
            math.inf if since is None else float(since),
        )


@dataclass
class Thermometers:
    """The locator's running view of its thermometers (air, deck), fed in time order: the lagged
    deck temperatures and the frost index (daily means of the air by the locator's own clock)."""

    _ema: list[float] = field(default_factory=list)
    _last_t: float | None = None
    _day: int | None = None
    _day_sum: float = 0.0
    _day_n: int = 0
    freezing_index_cday: float = 0.0
    """Degree-days below 0 °C since the frost began (while no thaw is under way)."""
    thawing_index_cday: float = 0.0
    """Degree-days above 0 °C since the frost began, paid back by later freezing days."""
    last_frost_day: float = -math.inf
    air_c: float = math.nan
    samples: int = 0

    def add(self, time_days: float, air_c: float, deck_c: float) -> None:
        """One reading (NaN readings are skipped: a thermometer that failed says nothing)."""
        if not (math.isfinite(time_days) and math.isfinite(air_c) and math.isfinite(deck_c)):
            return
        if self._last_t is not None and time_days < self._last_t:
            raise ValueError(
                f"thermometer reading at {time_days} d is older than the last ({self._last_t} d)"
            )
        if not self._ema or self._last_t is None:
            self._ema = [deck_c] * len(LAGS_H)
        else:
            dt_h = (time_days - self._last_t) * 24.0
            for i, tau in enumerate(LAGS_H):
                a = 1.0 if tau == 0 else 1.0 - math.exp(-dt_h / tau)
                self._ema[i] += a * (deck_c - self._ema[i])
        self._last_t = time_days
        self.air_c = air_c
        self.samples += 1
        day = math.floor(time_days)
        if self._day is not None and day != self._day and self._day_n:
            self._close_day(self._day_sum / self._day_n, self._day)
            self._day_sum, self._day_n = 0.0, 0
        self._day = day
        self._day_sum += air_c
        self._day_n += 1

    def _close_day(self, mean_c: float, day: int) -> None:
        if mean_c < 0:
            if self.thawing_index_cday > 0:
                self.thawing_index_cday = max(0.0, self.thawing_index_cday + mean_c)
            else:
                self.freezing_index_cday -= mean_c
        elif self.freezing_index_cday > 0:
            self.thawing_index_cday += mean_c
        if self.freezing_index_cday > 0 and self.thawing_index_cday >= THAW_RATIO * self.freezing_index_cday:
            self.freezing_index_cday = self.thawing_index_cday = 0.0
        if self.frost_index_cday > 0 or mean_c < 0:
            self.last_frost_day = day + 1.0

    @property
    def frost_index_cday(self) -> float:
        """Freezing degree-days not yet paid back by thawing ones (each thawing one pays back
        1/``THAW_RATIO``), °C·day; 0 once the ground is taken as thawed."""
        if self.freezing_index_cday <= 0:
            return 0.0
        return max(0.0, self.freezing_index_cday - self.thawing_index_cday / THAW_RATIO)

    @property
    def last_time_days(self) -> float | None:
        """Time of the newest reading taken in (None: none yet)."""
        return self._last_t

    def conditions(self, time_days: float) -> Conditions | None:
        """The conditions at a window (None before the first reading)."""
        if not self._ema:
            return None
        return Conditions(
            time_days,
            tuple(self._ema),
            self.air_c,
            self.frost_index_cday,
            max(0.0, time_days - self.last_frost_day),
        )


def _robust_scale(r: NDArray[np.float64], dof: int) -> tuple[float, NDArray[np.bool_]]:
    """Residual scale over the rows within 4 robust scales (a misread window must not blind the alarm)."""
    mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
    keep = np.abs(r - np.median(r)) <= 4.0 * mad if mad > 0 and r.size >= 8 else np.ones(r.size, bool)
    n = int(keep.sum())
    s = math.sqrt(float(np.sum(r[keep] ** 2)) / max(n - dof, 1))
    return s, keep


@dataclass
class HingeLagFit:
    lags_h: tuple[float, ...]
    """One lag, or two: f = a + b₁ T_τ₁ + b₂ T_τ₂ — two first-order lags in parallel approximate
    how a thick member's temperature really follows its surface (no single lag does: fitted on a
    month of daily swings, one lag extrapolated to the summer by −1σ of M1 on tuning seed 101)."""
    coefficients: list[float]
    """a, b₁[, b₂][, c] of f² (Hz²), c on min(T_τlast, 0) (the freezing hinge)."""
    hinge: bool
    scale_hz: float
    dof: int
    cov: list[list[float]]
    """(XᵀX)⁻¹ of the kept rows: a window's leverage."""
    rms_by_lag: dict[str, float]

    @property
    def lag_h(self) -> float:
        """The slowest lag (for plots)."""
        return self.lags_h[-1]

    def design(self, c: Conditions) -> NDArray[np.float64]:
        t = [c.deck_lagged_c[LAGS_H.index(lag)] for lag in self.lags_h]
        return np.array([1.0, *t] + ([min(t[-1], 0.0)] if self.hinge else []))

    def predict(self, c: Conditions) -> tuple[float, float]:
        """(f̂, leverage); the model is of f² (see ``fit_hinge_lag``)."""
        x = self.design(c)
        return math.sqrt(max(float(x @ np.array(self.coefficients)), 0.0)), float(x @ np.array(self.cov) @ x)


def fit_hinge_lag(conds: list[Conditions], f: NDArray[np.float64]) -> HingeLagFit:
    """Least squares over every single lag and every pair of lags of ``LAGS_H``; the smallest
    residual scale (per degree of freedom) wins. Rows beyond 4 robust scales are left out."""
    best: HingeLagFit | None = None
    rms_by_lag: dict[str, float] = {}
    lagged = np.array([c.deck_lagged_c for c in conds])
    candidates: list[tuple[int, ...]] = [(i,) for i in range(len(LAGS_H))]
    candidates += [(i, j) for i in range(len(LAGS_H)) for j in range(i + 1, len(LAGS_H))]
    for cand in candidates:
        cols = [np.ones(len(conds))] + [lagged[:, i] for i in cand]
        hinge = bool(np.mean(lagged[:, cand[-1]] < 0) >= HINGE_MIN_SHARE)
        if hinge:
            cols.append(np.minimum(lagged[:, cand[-1]], 0.0))
        X = np.column_stack(cols)
        if X.shape[0] <= X.shape[1] + 2:
            continue
        keep = np.ones(len(conds), bool)
        y = f**2  # stiffness, not frequency, is linear in E and so in T (f² = a + b T exactly to
        # first order in the eigenvalue: a linear f misfits a year by −1σ of M1 at 25 °C)
        for _ in range(2):  # fit, clip beyond 4 robust scales, fit again
            beta, *_ = np.linalg.lstsq(X[keep], y[keep], rcond=None)
            _, keep = _robust_scale(f - np.sqrt(np.maximum(X @ beta, 0.0)), X.shape[1])
        beta, *_ = np.linalg.lstsq(X[keep], y[keep], rcond=None)
        r = f[keep] - np.sqrt(np.maximum(X[keep] @ beta, 0.0))
        s = math.sqrt(float(np.sum(r**2)) / max(int(keep.sum()) - X.shape[1], 1))
        name = "+".join(f"{LAGS_H[i]:g}" for i in cand)
        rms_by_lag[name] = s
        if best is None or s < best.scale_hz:
            cov = np.linalg.pinv(X[keep].T @ X[keep])
            lags = tuple(LAGS_H[i] for i in cand)
            best = HingeLagFit(
                lags, [float(b) for b in beta], hinge, s, int(keep.sum()) - X.shape[1], cov.tolist(), {}
            )
    if best is None:
        raise ValueError(f"{len(conds)} training windows: too few to fit a temperature model")
    best.rms_by_lag = rms_by_lag
    return best


@dataclass
class PcaFit:
    modes: list[str]
    mean: list[float]
    std: list[float]
    components: list[list[float]]
    """Kept principal directions (standardised space), rows."""
    explained: list[float]
    scale: list[float]
    """Residual scale per mode, Hz."""
    dof: int

    def residuals(self, values: dict[str, float]) -> dict[str, float]:
        """Residual (Hz) per mode present, the environment projected out by least squares on the
        modes present (a mode missing this window does not stop the others being scored)."""
        have = [i for i, m in enumerate(self.modes) if m in values and math.isfinite(values[m])]
        if not have:
            return {}
        mu, sd = np.array(self.mean)[have], np.array(self.std)[have]
        x = (np.array([values[self.modes[i]] for i in have]) - mu) / sd
        P = np.array(self.components)[:, have].T  # modes × k
        if P.shape[0] <= P.shape[1]:
            return {}
        a, *_ = np.linalg.lstsq(P, x, rcond=None)
        r = (x - P @ a) * sd
        return {self.modes[i]: float(ri) for i, ri in zip(have, r, strict=True)}


def fit_pca(rows: list[dict[str, float]], modes: list[str]) -> PcaFit | None:
    if len(modes) < 2:
        return None  # nothing to project a common driver out of
    F = np.array([[r.get(m, math.nan) for m in modes] for r in rows])
    F = F[np.all(np.isfinite(F), axis=1)]
    if F.shape[0] < 2 * len(modes) + 2:
        return None
    mu, sd = F.mean(axis=0), F.std(axis=0, ddof=1)
    sd = np.where(sd > 0, sd, 1.0)
    Z = (F - mu) / sd
    _, s, vt = np.linalg.svd(Z, full_matrices=False)
    share = s**2 / np.sum(s**2)
    k = int(np.searchsorted(np.cumsum(share), PCA_VARIANCE) + 1)
    k = min(k, len(modes) - 1)
    fit = PcaFit(
        list(modes), mu.tolist(), sd.tolist(), vt[:k].tolist(), share[:k].tolist(), [], F.shape[0] - k - 1
    )
    res = np.array([[fit.residuals(dict(zip(modes, row, strict=True)))[m] for m in modes] for row in F])
    fit.scale = [_robust_scale(res[:, j], k + 1)[0] for j in range(len(modes))]
    return fit


@dataclass
class Compensation:
    """Training windows in, per-mode models out; scores windows once fitted."""

    model: str = "hinge-lag"
    rows: list[tuple[Conditions, dict[str, tuple[float, float]]]] = field(default_factory=list)
    """Training windows: conditions and key → (frequency Hz, σ Hz)."""
    skipped_frost: int = 0
    hinge: dict[str, HingeLagFit] = field(default_factory=dict)
    pca: PcaFit | None = None
    flat: dict[str, tuple[float, float, int]] = field(default_factory=dict)
    """``none``: key → (mean Hz, scale Hz, dof)."""
    fitted: bool = False
    pca_keys: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"compensation model {self.model!r}: choose {', '.join(MODELS)}")

    def add(self, conditions: Conditions, values: dict[str, tuple[float, float]]) -> bool:
        """A healthy training window (False: skipped, the ground may be frozen)."""
        if conditions.frost_possible:
            self.skipped_frost += 1
            return False
        self.rows.append((conditions, dict(values)))
        return True

    def fit(self, pca_keys: tuple[str, ...]) -> None:
        keys = sorted({k for _, v in self.rows for k in v})
        for key in keys:
            conds = [c for c, v in self.rows if key in v]
            f = np.array([v[key][0] for c, v in self.rows if key in v])
            if f.size < 6:
                continue
            self.hinge[key] = fit_hinge_lag(conds, f)
            _, keep = _robust_scale(f - np.median(f), 1)
            self.flat[key] = (float(np.mean(f[keep])), float(np.std(f[keep], ddof=1)), int(keep.sum()) - 1)
        self.pca_keys = tuple(k for k in pca_keys if k in self.flat)
        self.pca = fit_pca(
            [{k: v[k][0] for k in self.pca_keys if k in v} for _, v in self.rows], list(self.pca_keys)
        )
        self.fitted = True

    def predict_hz(self, key: str, c: Conditions) -> float | None:
        """Where this mode should be in these conditions (hinge-lag; the training mean otherwise)."""
        if key in self.hinge and self.model == "hinge-lag":
            return self.hinge[key].predict(c)[0]
        if key in self.flat:
            return self.flat[key][0]
        return None

    def scores(self, c: Conditions, values: dict[str, tuple[float, float]]) -> dict[str, Score]:
        """key → Score for every key this window identified that the model covers."""
        out: dict[str, Score] = {}
        if self.model == "pca" and self.pca is not None:
            present = {k: values[k][0] for k in self.pca_keys if k in values}
            res = self.pca.residuals(present)
            for k, r in res.items():
                j = self.pca.modes.index(k)
                f = values[k][0]
                sd = max(self.pca.scale[j], values[k][1] if math.isfinite(values[k][1]) else 0.0)
                out[k] = Score(r / sd, self.pca.dof, 100.0 * r / (f - r), 100.0 * sd / (f - r))
            others = [k for k in values if k not in self.pca_keys]
        else:
            others = list(values)
        for k in others:
            f, sigma = values[k]
            sig = sigma if math.isfinite(sigma) else 0.0
            if self.model == "hinge-lag" and k in self.hinge:
                h = self.hinge[k]
                fhat, lev = h.predict(c)
                sd = max(h.scale_hz * math.sqrt(1.0 + lev), sig)
                dof = h.dof
            elif k in self.flat:
                fhat, scale, dof = self.flat[k]
                sd = max(scale * math.sqrt(1.0 + 1.0 / (dof + 1)), sig)
            else:
                continue
            if sd <= 0 or dof < 1:
                continue
            out[k] = Score((f - fhat) / sd, dof, 100.0 * (f - fhat) / fhat, 100.0 * sd / fhat)
        return out

    def to_json(self) -> dict[str, Any]:
        """The training windows (what the fit is made from, so a restarted locator refits it
        exactly) and the fit itself (for people)."""
        return {
            "model": self.model,
            "skipped_frost": self.skipped_frost,
            "rows": [[c.to_json(), {k: list(v) for k, v in vals.items()}] for c, vals in self.rows],
            "fit": self.summary(),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any], model: str | None = None) -> Compensation:
        """A saved compensation's training windows, unfitted (the locator fits it when its
        baseline is complete); ``model``: score with this model instead of the saved one."""
        try:
            rows = [
                (Conditions.from_json(c), {str(k): (float(v[0]), float(v[1])) for k, v in vals.items()})
                for c, vals in d["rows"]
            ]
            return cls(model or str(d["model"]), rows, int(d.get("skipped_frost", 0)))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"not a saved compensation ({exc})") from None

    def summary(self) -> dict[str, Any]:
        """The fit, for /diagnostics and the saved baseline."""
        times = [c.time_days for c, _ in self.rows]
        return {
            "model": self.model,
            "training_windows": len(self.rows),
            "training_days": [min(times), max(times)] if times else [],
            "skipped_frost": self.skipped_frost,
            "hinge_lag": {
                k: {
                    "lag_h": h.lag_h,
                    "lags_h": list(h.lags_h),
                    "hinge": h.hinge,
                    "coefficients": h.coefficients,
                    "scale_hz": h.scale_hz,
                    "dof": h.dof,
                    "rms_by_lag_hz": h.rms_by_lag,
                }
                for k, h in self.hinge.items()
            },
            "pca": None
            if self.pca is None
            else {"modes": self.pca.modes, "explained": self.pca.explained, "scale_hz": self.pca.scale},
            "flat": {k: {"mean_hz": m, "scale_hz": s, "dof": d} for k, (m, s, d) in self.flat.items()},
        }

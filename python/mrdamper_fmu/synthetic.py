"""Stochastic ground motions: Clough-Penzien filtered white noise with a time envelope, seeded.

The acceleration is a uniformly modulated process a(t) = e(t)·s(t): s(t) is stationary Gaussian
white noise passed through the Clough-Penzien filter (Clough & Penzien, *Dynamics of Structures*,
1975; the Kanai-Tajimi soil filter followed by a second-order high-pass that removes the white
noise's unbounded ground displacement),

    H(ω) = (ω_g² + 2iζ_g ω_g ω) / (ω_g² − ω² + 2iζ_g ω_g ω)  ·  ω² / (ω_f² − ω² + 2iζ_f ω_f ω),

and e(t) is an envelope of the shape of Jennings, Housner & Tsai (1968): (t/t_1)² while it rises,
1 over the strong phase up to t_2, exp(−c·(t − t_2)) after. ``SOILS`` holds the filter parameters
for firm, medium and soft soil as tabulated by Der Kiureghian & Neuenhofer (1992) (ζ_f = 0.6,
ω_f = ω_g/10); the envelope, ``ENVELOPE``, is chosen here (2 s rise, 10 s strong phase, decay to
0.5 % by the end of a 30 s record, sampled every 0.01 s as the PEER records), not taken from a
magnitude-calibrated model. The records are generated at prototype time scale, like the PEER
records, and time-scaled with them by the sweep.

The filtering is done in the frequency domain on a zero-padded, longer noise record (20 s of lead-in
that is discarded, so the filtered noise is stationary when the envelope starts); the result is
normalized to a PGA of 1 g (the sweep scales every record to the PGA it asks for). Record ``index``
of seed ``seed`` uses ``numpy.random.default_rng([seed, index])``: the same (seed, index, soil)
always gives the same record, independently of how many other records are generated.
"""

from __future__ import annotations

import math

import numpy as np

from .groundmotion import G, GroundMotion

# Clough-Penzien parameters (rad/s, –) per soil type: Der Kiureghian & Neuenhofer (1992).
SOILS = {
    "firm": {"omega_g": 15.0, "zeta_g": 0.6, "omega_f": 1.5, "zeta_f": 0.6},
    "medium": {"omega_g": 10.0, "zeta_g": 0.4, "omega_f": 1.0, "zeta_f": 0.6},
    "soft": {"omega_g": 5.0, "zeta_g": 0.2, "omega_f": 0.5, "zeta_f": 0.6},
}
DEFAULT_SOIL = "firm"
# Time envelope (s, 1/s) and sampling, at prototype time scale.
ENVELOPE = {"t1": 2.0, "t2": 12.0, "c": 0.3, "duration": 30.0}
DT = 0.01
LEAD_IN = 20.0  # s of filtered noise discarded before the record starts


def clough_penzien(omega, omega_g: float, zeta_g: float, omega_f: float, zeta_f: float) -> np.ndarray:
    """The Clough-Penzien transfer function H(ω) from white noise to ground acceleration."""
    w = np.asarray(omega, dtype=float)
    kt = (omega_g**2 + 2j * zeta_g * omega_g * w) / (omega_g**2 - w**2 + 2j * zeta_g * omega_g * w)
    hp = w**2 / (omega_f**2 - w**2 + 2j * zeta_f * omega_f * w)
    return kt * hp


def envelope(t, t1: float = ENVELOPE["t1"], t2: float = ENVELOPE["t2"], c: float = ENVELOPE["c"]) -> np.ndarray:
    """Jennings-Housner-Tsai shaped envelope: (t/t1)² up to t1, 1 up to t2, exp(−c(t − t2)) after."""
    t = np.asarray(t, dtype=float)
    return np.where(t < t1, (t / t1) ** 2, np.where(t <= t2, 1.0, np.exp(-c * (t - t2))))


def name(seed: int, index: int, soil: str = DEFAULT_SOIL) -> str:
    """The record name of synthetic record ``index`` of ``seed``: ``synthetic-<soil>-s<seed>-<index>``."""
    return f"synthetic-{soil}-s{int(seed)}-{int(index):03d}"


def source(seed: int, index: int, soil: str = DEFAULT_SOIL) -> str:
    """The sweep's source string of that record (``synthetic:<soil>:<seed>:<index>``)."""
    return f"synthetic:{soil}:{int(seed)}:{int(index)}"


def generate(seed: int, index: int, soil: str = DEFAULT_SOIL, dt: float = DT,
             duration: float = ENVELOPE["duration"]) -> GroundMotion:
    """Synthetic record ``index`` of ``seed`` (m/s², PGA 1 g, prototype time scale)."""
    if soil not in SOILS:
        raise ValueError(f"unknown soil {soil!r}: one of {', '.join(SOILS)}")
    if int(seed) < 0 or int(index) < 0:
        raise ValueError("seed and index must be non-negative")
    p = SOILS[soil]
    n = int(round(duration / dt)) + 1
    lead = int(round(LEAD_IN / dt))
    rng = np.random.default_rng([int(seed), int(index)])
    w = rng.standard_normal(lead + n)
    m = 1 << int(math.ceil(math.log2(2 * (lead + n))))  # zero padding: no wrap-around of the filter
    spec = np.fft.rfft(w, m)
    omega = 2 * math.pi * np.fft.rfftfreq(m, dt)
    s = np.fft.irfft(spec * clough_penzien(omega, **p), m)[lead:lead + n]
    a = envelope(np.arange(n) * dt) * s
    a *= G / np.max(np.abs(a))
    title = f"synthetic Clough-Penzien ({soil} soil) seed {int(seed)} #{int(index)}"
    return GroundMotion(a, dt, title, source(seed, index, soil))

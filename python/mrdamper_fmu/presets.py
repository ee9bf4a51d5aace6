"""The plant parameter sets of docs/model.md §1 as FMU start-value dicts (SI units).

This is the single Python source of the presets; ``tests/test_examples_presets.py`` runs the FMU
with each dict and compares against ``mrdamper simulate --preset NAME`` (the Rust source).
"""

from __future__ import annotations

PLANT_PARAMETERS = (
    "c0a", "c0b", "k0", "c1a", "c1b", "k1", "x0",
    "alpha_a", "alpha_b", "gamma", "beta", "A", "n", "eta",
)

PRESETS: dict[str, dict[str, float]] = {
    # The paper's Table 1 with the transcription's dropped zeros restored (the FMU's start values).
    "alvarez2002": {
        "c0a": 2020.0, "c0b": 268.0, "k0": 1500.0, "c1a": 35000.0, "c1b": 7070.0,
        "k1": 0.0, "x0": 0.0, "alpha_a": 4490.0, "alpha_b": 63800.0,
        "gamma": 3.93e5, "beta": 3.93e5, "A": 47.2, "n": 2.0, "eta": 251.0,
    },
    # Spencer, Dyke, Sain & Carlson (1997), the prototype damper of Dyke et al. (1996).
    "spencer1997": {
        "c0a": 2100.0, "c0b": 350.0, "k0": 4690.0, "c1a": 28300.0, "c1b": 295.0,
        "k1": 500.0, "x0": 0.143, "alpha_a": 14000.0, "alpha_b": 69500.0,
        "gamma": 3.63e6, "beta": 3.63e6, "A": 301.0, "n": 2.0, "eta": 190.0,
    },
}

PRESET_NAMES = tuple(PRESETS)


def preset(name: str) -> dict[str, float]:
    """A fresh copy of the named preset: {parameter name: SI value}."""
    try:
        return dict(PRESETS[name])
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}") from None


def start_values(preset_name: str | None = None, **overrides) -> dict[str, float]:
    """Start values for the FMU: a preset (optional) updated with keyword overrides.

    ``start_values("spencer1997", lambda_=0.998, identification_enabled=False)``; a trailing
    underscore is dropped so Python keywords (``lambda``) can be given.
    """
    values: dict = preset(preset_name) if preset_name else {}
    for k, v in overrides.items():
        values[k[:-1] if k.endswith("_") else k] = v
    return values

"""Laboratory rig mode: a tyre pressed on a moving surface at constant load and sliding speed,
locked or held at a prescribed slip, for a given time or distance (the sliding-tyre and
rubber-block tests that tyre laboratories run). The tread heat, wear and friction use the same
code as a touchdown; only the gear and the wheel's spin are replaced by the rig's constants.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from touchdown.batch import simulate
from touchdown.params import REGISTRY
from touchdown.scenarios import InputError, check_value


def rig_duration(speed: float, *, distance: float | None, time: float | None, dt_thermal: float):
    """Test time [s] from a sliding distance [m] or a time [s], rounded up to whole thermal
    steps (the simulated time is static)."""
    if (distance is None) == (time is None):
        raise InputError("give exactly one of distance [m] or time [s] for a rig test")
    name, value = ("time", time) if time is not None else ("distance", distance)
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"{name} = {value!r} is not allowed: must be > 0")
    duration = time if time is not None else distance / float(speed)
    longest = REGISTRY["numerics.t_end"][2].hi  # the simulated time's upper limit
    if time is not None and duration > longest:
        raise InputError(f"time = {time:g} s is too long: must be at most {longest:g} s")
    if duration > longest:
        raise InputError(
            f"distance = {distance:g} m at speed = {float(speed):g} m/s takes {duration:g} s: "
            f"must take at most {longest:g} s (numerics.t_end)"
        )
    steps = math.ceil(duration / dt_thermal - 1e-9)
    return steps * dt_thermal


def simulate_rig(
    rows: Any = None,
    *,
    distance: float | None = None,
    time: float | None = None,
    overrides: dict[str, Any] | None = None,
    **simulate_options: Any,
) -> pd.DataFrame:
    """Rig tests, one row each: ``rig.load`` [N], ``speed`` [m/s] (sliding surface speed),
    ``rig.slip`` [-] (1 = locked, default), and any parameter by dotted name, for ``distance``
    [m] or ``time`` [s]. Returns the metrics of :func:`touchdown.simulate` plus ``rig_time_s``
    and ``rig_distance_m``; the mechanical metrics are the rig's constants.
    """
    rows = [{}] if rows is None else ([rows] if isinstance(rows, dict) else list(rows))
    overrides = dict(overrides or {})
    dt = overrides.get("numerics.dt", REGISTRY["numerics.dt"][2].default)
    every = overrides.get("numerics.thermal_every", REGISTRY["numerics.thermal_every"][2].default)
    speed_default = REGISTRY["speed"][2].default
    resolved = []
    for i, row in enumerate(rows):
        speed = row.get("speed", overrides.get("speed", speed_default))
        check_value("speed", speed, f"row {i}: ")  # before the duration divides by it
        t_end = rig_duration(speed, distance=distance, time=time, dt_thermal=dt * every)
        resolved.append({**row, "rig.mode": "on", "numerics.t_end": t_end})
    frame = simulate(resolved, overrides=overrides, **simulate_options)
    table_t = pd.Series([r["numerics.t_end"] for r in resolved], index=frame.index)
    frame.insert(3, "rig_time_s", table_t)
    frame.insert(4, "rig_distance_m", frame["speed"] * table_t)
    return frame


__all__ = ["rig_duration", "simulate_rig"]

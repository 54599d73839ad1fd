"""The static choices of one compiled batch: model options and numerics (:class:`Config`).

Hashable, passed to ``jit`` as a static argument; each field's metadata is its registry entry.
"""

from __future__ import annotations

from dataclasses import dataclass

from touchdown.core.spec import _param


@dataclass(frozen=True)
class Config:
    """Static choices: model options and numerics. Hashable; one value per compiled batch."""

    friction_model: str = _param(
        "friction.model",
        "constant",
        "",
        "friction law",
        choices=("constant", "burckhardt"),
        static=True,
    )
    partition: str = _param(
        "thermal.partition",
        "contact",
        "",
        "how friction heat is shared with the runway",
        choices=("fixed", "effusivity", "contact"),
        static=True,
    )
    decomposition_model: str = _param(
        "thermal.decomposition_model",
        "off",
        "",
        "the tread rubber's decomposition at the surface (docs/model.md §22): `arrhenius`, two "
        "parallel first-order steps absorbing their heat; `off`: none",
        choices=("off", "arrhenius"),
        static=True,
    )
    wheel_model: str = _param(
        "tyre.wheel_model",
        "rigid",
        "",
        "wheel: one rigid body, or tread `ring` and rim coupled by the sidewall",
        choices=("rigid", "ring"),
        static=True,
    )
    prespin_mode: str = _param(
        "tyre.prespin_mode",
        "whole",
        "",
        "pre-spin of the `whole` wheel, or of the rim only (`rim_only`, `ring`)",
        choices=("whole", "rim_only"),
        static=True,
    )
    strut_model: str = _param(
        "gear.strut_model",
        "linear",
        "",
        "oleo: linear spring-damper, or polytropic gas spring with orifice damping",
        choices=("linear", "polytropic"),
        static=True,
    )
    bogie_model: str = _param(
        "gear.bogie_model",
        "off",
        "",
        "a bogie's axles on a pitching beam (docs/model.md §20); `off`: one axle",
        choices=("off", "on"),
        static=True,
    )
    fore_aft_model: str = _param(
        "gear.fore_aft_model",
        "rigid",
        "",
        "the axle's fore-aft freedom on the gear's bending stiffness (docs/model.md §21); "
        "`rigid`: none",
        choices=("rigid", "elastic"),
        static=True,
    )
    bogie_axles: int = _param(
        "gear.bogie_axles", 2, "-", "axles of the bogie (`gear.bogie_model`)", 1, 3,
        integer=True, static=True,
    )  # fmt: skip
    friction_temperature: str = _param(
        "friction.temperature_model",
        "off",
        "",
        "friction falling with the tread surface temperature",
        choices=("off", "exponential"),
        static=True,
    )
    water_model: str = _param(
        "friction.water_model",
        "off",
        "",
        "water on the runway (docs/model.md §18): `on` where water_depth > 0 unless set",
        choices=("off", "on"),
        static=True,
    )
    lateral_model: str = _param(
        "tyre.lateral_model",
        "off",
        "",
        "side force of a crabbed touchdown (docs/model.md §19): `brush` where crab_angle != 0 "
        "unless set",
        choices=("off", "brush"),
        static=True,
    )
    rig_mode: str = _param(
        "rig.mode",
        "off",
        "",
        "laboratory rig instead of a touchdown: constant rig.load, speed and rig.slip",
        choices=("off", "on"),
        static=True,
    )
    radius_model: str = _param(
        "tyre.radius_model",
        "deflected",
        "",
        "rolling radius: R - delta/3 (`deflected`) or R (`rigid`)",
        choices=("deflected", "rigid"),
        static=True,
    )
    dt: float = _param(
        "numerics.dt", 1e-5, "s", "mechanical time step", 0.0, 1e-3, lo_open=True, static=True
    )
    thermal_every: int = _param(
        "numerics.thermal_every",
        40,
        "-",
        "mechanical steps per thermal step",
        1,
        1000,
        integer=True,
        static=True,
    )
    n_theta: int = _param(
        "numerics.n_theta",
        256,
        "-",
        "tread columns around the circumference",
        8,
        8192,
        integer=True,
        static=True,
    )
    n_z: int = _param(
        "numerics.n_z", 16, "-", "tread cells in depth", 2, 256, integer=True, static=True
    )
    depth: float = _param(
        "numerics.depth",
        4e-3,
        "m",
        "depth of the tread grid (>= thermal.report_depth)",
        0.0,
        0.1,
        lo_open=True,
        static=True,
    )
    dz0: float = _param(
        "numerics.dz0",
        1e-5,
        "m",
        "thickness of the surface cell",
        0.0,
        1e-3,
        lo_open=True,
        static=True,
    )
    t_end: float = _param(
        "numerics.t_end",
        0.2,
        "s",
        "simulated time after first contact",
        0.0,
        10.0,
        lo_open=True,
        static=True,
    )
    t_max: float = _param(
        "numerics.t_max",
        1.0,
        "s",
        "longest simulated time: a touchdown still slipping at numerics.t_end (or with "
        "numerics.extend_to_load_peak on, whose vertical load has not peaked) runs again for "
        "twice as long, up to this (rounded down to whole thermal steps)",
        0.0,
        10.0,
        lo_open=True,
        static=True,
        compare=False,  # read by the host (batch.extend_unsettled), not by the kernel
    )
    extend_to_load_peak: str = _param(
        "numerics.extend_to_load_peak",
        "off",
        "",
        "`on`: a touchdown whose vertical load is still rising at numerics.t_end runs longer, "
        "like one still slipping (docs/model.md §21); `off`: its `load_peaked` says so",
        choices=("off", "on"),
        static=True,
        compare=False,  # read by the host (batch.extend_unsettled), not by the kernel
    )
    peak_sharpness: float = _param(
        "numerics.peak_sharpness",
        1.0,
        "K",
        "temperature scale of the smooth peak (gradients)",
        0.0,
        100.0,
        lo_open=True,
        static=True,
    )
    slip_sharpness: float = _param(
        "numerics.slip_sharpness",
        2e-3,
        "-",
        "slip-ratio scale of the smooth skid time",
        0.0,
        1.0,
        lo_open=True,
        static=True,
    )

    @property
    def axles(self) -> int:
        """Axles of the gear the kernel steps: the bogie's with its model on, else 1 (a rig
        holds one wheel)."""
        on = self.bogie_model == "on" and self.rig_mode == "off"
        return self.bogie_axles if on else 1

    @property
    def n_thermal(self) -> int:
        """Number of thermal steps in ``t_end`` (validated to be a whole number)."""
        return round(self.t_end / (self.dt * self.thermal_every))

    @property
    def dt_thermal(self) -> float:
        return self.dt * self.thermal_every


"""An independent NumPy implementation of the touchdown model, for speed and physics comparison.

Written from ``docs/model.md`` (the equations and the numerical choices: semi-implicit
gear and spin steps, thermal sub-stepping, graded depth grid, explicit stencil, reported
temperature window, Archard wear), sharing no code with the package: it imports nothing from
``touchdown``. It works the way a user without JAX would: one scenario at a time, a Python loop
over time steps with scalar mechanics, NumPy arrays for the tread grid.

Precision: ``float64`` (default) computes the scalars as Python floats, the fastest scalars
Python has; ``float32`` computes every quantity in float32 as the package's float32 run does:
NumPy float32 scalars for the mechanics (Python has no float32 scalar) and float32 arrays for the
grid.

Input: a mapping of every dotted parameter name to its value for one row (e.g. a row of
``touchdown.build_table(...)``: only the input resolution is shared, not the model). Output: the
section-10 metrics under the package's names.

Covered: friction ``constant`` and ``burckhardt``; partitions ``fixed``, ``effusivity`` and
``contact``; radius models ``deflected`` and ``rigid``; the rigid wheel, the linear strut, no
temperature-dependent friction, no rig (the model options of issue 4 are tested against their own
analytic cases in ``tests/test_options.py``).
"""

from __future__ import annotations

import math

import numpy as np

G = 9.81
FULL_SKID, SETTLED = 0.95, 0.02


def graded_cells(n_z: int, depth: float, dz0: float) -> np.ndarray:
    """Cell thicknesses dz0 r^i summing to ``depth``: r from bisection on the geometric sum."""

    def excess(r):
        total = n_z * dz0 if abs(r - 1.0) < 1e-15 else dz0 * (r**n_z - 1.0) / (r - 1.0)
        return total - depth

    lo, hi = 1.0, 1.0 + 1.0
    while excess(hi) < 0:
        hi = 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if excess(mid) < 0:
            lo = mid
        else:
            hi = mid
    cells = dz0 * (0.5 * (lo + hi)) ** np.arange(n_z)
    return cells * depth / cells.sum()


def _friction(vs, p, model, fm):
    """(F_x / F_R, its derivative in the slip speed, clipped at 0); ``fm``: math or numpy."""
    f, df = _friction_raw(vs, p, model, fm)
    return f, max(df, 0.0)


def _friction_raw(vs, p, model, fm):
    """(F_x / F_R, its derivative in the slip speed)."""
    eps, v = p["friction.slip_speed_scale"], p["speed"]
    th = fm.tanh(vs / eps)
    dth = (1.0 - th * th) / eps
    if model == "constant":
        mu, dmu = p["mu"], 0.0
    else:
        c1, c2, c3, c4 = (p[f"friction.c{i}"] for i in range(1, 5))
        lam = abs(vs) / v
        beyond = lam > 1.0  # the curve is held at its full-slide value past lambda = 1
        lam = min(lam, 1.0)
        damp = fm.exp(-c4 * lam * v)
        base = c1 * (1.0 - fm.exp(-c2 * lam)) - c3 * lam
        dmu_dlam = (c1 * c2 * fm.exp(-c2 * lam) - c3) * damp - base * c4 * v * damp
        dmu_dlam = 0.0 if beyond else dmu_dlam
        mu = base * damp
        sign = 0.0 if vs == 0 else fm.copysign(1.0, vs)
        dmu = dmu_dlam * sign / v
    return mu * th, dmu * th + mu * dth


def _mean_overlap(start, travel, arc, half):
    """Each column's overlap with the patch [-half, half], averaged over its start moving from
    ``start`` through ``travel`` (>= 0): the overlap is linear in the start between its four
    corners, so the trapezoid rule between the corners that fall inside the travel is exact."""

    def overlap(s):
        return np.maximum(np.minimum(s + arc, half) - np.maximum(s, -half), 0.0)

    if travel == 0:
        return overlap(start)
    end = start + travel
    corners = np.sort(np.array([-half - arc, -half, half - arc, half], dtype=start.dtype))
    points = np.vstack([start, np.clip(corners[:, None], start, end), end])  # (6, n_theta)
    values = overlap(points)
    total = (0.5 * (values[:-1] + values[1:]) * np.diff(points, axis=0)).sum(axis=0)
    return total / travel


def _patch(load, p, fm=math):
    """Contact area, length of the elliptic footprint (width capped at the tyre width)."""
    area = max(load, 0.0) / p["inflation_pressure"]
    ratio = p["tyre.footprint_ratio"]
    width = fm.sqrt(4.0 * area / (math.pi * ratio)) if area > 0 else 0.0
    if width > p["tyre.width"]:
        return area, 4.0 * area / (math.pi * p["tyre.width"]), p["tyre.width"]
    return area, ratio * width, width


def _crossing(t, dt, before, after, level):
    den = before - after
    return t + dt * ((before - level) / den if den != 0 else 0.0)


def _shore_hardness_pa(temp, p):
    shore = p["wear.shore_20"] + (p["wear.shore_200"] - p["wear.shore_20"]) * (temp - 20.0) / 180.0
    shore = min(max(shore, 40.0), 80.0)
    return 1e6 * 0.0981 * (56.0 + 7.62336 * shore) / (0.137505 * (254.0 - 2.54 * shore))


def _window_mean(values, half):
    """Mean of the periodic step profile ``values`` over [j + 1/2 - half, j + 1/2 + half]."""
    n = values.size
    cum = np.concatenate([np.zeros(1, values.dtype), np.cumsum(values)])

    def integral(x):  # integral of the profile from 0 to x (x may wrap several turns)
        turns, rest = np.divmod(x, n)
        whole = np.floor(rest)
        cell = whole.astype(int)
        return turns * cum[-1] + cum[cell] + (rest - whole) * values[cell]

    centre = np.arange(n, dtype=values.dtype) + 0.5
    return (integral(centre + half) - integral(centre - half)) / (2.0 * half)


#: 14 CFR 25.109(c)(1) rows (psi, x^3, x^2, x, 1) with x = V / 100 kt; Horne's V_p coefficients
WET_TABLE = (
    (50.0, -0.0350, 0.306, -0.851, 0.883),
    (100.0, -0.0437, 0.320, -0.805, 0.804),
    (200.0, -0.0331, 0.252, -0.658, 0.692),
    (300.0, -0.0401, 0.263, -0.611, 0.614),
)
KT, PSI_PA = 0.5144444444444445, 6894.757


class _Water:
    """Water on the runway (docs/model.md §18), written apart from the package: the factor W on
    the friction curve, its slope in the slip speed, the lift share and the sinks."""

    def __init__(self, p, dry_peak, fm):
        self.on = p.get("friction.water_model", "off") == "on" and p["water_depth"] > 0
        v, psi = p["speed"], p["inflation_pressure"] / PSI_PA
        x = min(v / KT, 200.0) / 100.0
        curve = [a * x**3 + b * x**2 + c * x + d for _, a, b, c, d in WET_TABLE]
        mu_wet = float(np.interp(psi, [row[0] for row in WET_TABLE], curve))
        self.wet = min(mu_wet / dry_peak, 1.0)
        self.floor = p["friction.hydroplaning_mu"] / dry_peak
        drain = p["friction.drainage_depth"]
        self.reach = min(max((p["water_depth"] - drain) / drain, 0.0), 1.0)
        self.root = fm.sqrt(psi * 1000.0 / p["water_density"]) * KT  # V_p per unit coefficient
        self.v = v

    def lift(self, vs):
        """(L, dL/dvs)."""
        share = 1.0 - vs / self.v
        inside = 0.0 <= share <= 1.0
        share = min(max(share, 0.0), 1.0)
        vp = (7.7 + 1.3 * share) * self.root
        dvp = -1.3 * self.root / self.v if inside else 0.0
        lift = self.reach * (self.v / vp) ** 2
        return lift, -2.0 * lift / vp * dvp

    def factor(self, vs):
        """(W, dW/dvs): 1 and 0 when dry."""
        if not self.on:
            return 1.0, 0.0
        lift, dlift = self.lift(vs)
        scaled = self.wet * (1.0 - lift)
        return (scaled, -self.wet * dlift) if scaled > self.floor else (self.floor, 0.0)


def _dry_peak(p, model, fm):
    if model == "constant":
        return p["mu"]
    c1, c2, c3, c4 = (p[f"friction.c{i}"] for i in range(1, 5))
    lam = min(max(fm.log(max(c1 * c2 / max(c3, 1e-30), 1.0)) / c2, 0.0), 1.0)
    return (c1 * (1.0 - fm.exp(-c2 * lam)) - c3 * lam) * fm.exp(-c4 * lam * p["speed"])


def simulate(p: dict, precision: str = "float64") -> dict:
    """One touchdown from first contact to ``numerics.t_end``; the metrics as a dict, computed in
    ``precision`` (``float64`` or ``float32``, see the module docstring)."""
    for option, default in (
        ("tyre.wheel_model", "rigid"),
        ("gear.strut_model", "linear"),
        ("friction.temperature_model", "off"),
        ("rig.mode", "off"),
        ("tyre.lateral_model", "off"),
        ("thermal.decomposition_model", "off"),
    ):
        if p.get(option, default) != default:
            raise NotImplementedError(f"the NumPy reference covers {option} = {default} only")
    if precision not in ("float64", "float32"):
        raise ValueError(f"precision = {precision!r} is not allowed: float64 or float32")
    dtype = np.dtype(precision)
    fm = math  # the scalar functions: math for Python floats, numpy for float32 scalars
    if precision == "float32":  # every input value a float32 scalar, as the package casts them
        fm = np
        p = {k: np.float32(v) if isinstance(v, float) else v for k, v in p.items()}
    dt, every = p["numerics.dt"], int(p["numerics.thermal_every"])
    n_theta, n_z = int(p["numerics.n_theta"]), int(p["numerics.n_z"])
    n_thermal = round(p["numerics.t_end"] / (dt * every))
    dt_th = dt * every
    friction_model, partition = p["friction.model"], p["thermal.partition"]
    rigid = p["tyre.radius_model"] == "rigid"

    v, m, mw = p["speed"], p["mass"], p["gear.wheel_mass"]
    k, c = p["gear.strut_stiffness"], p["gear.strut_damping"]
    kt, ct = p["tyre.vertical_stiffness"], p["tyre.vertical_damping"]
    big_r, inertia, torque = p["tyre.radius"], p["tyre.inertia"], p["spin_torque"]
    weight = m * (1.0 - p["gear.lift_fraction"]) * G
    sharp_slip, sharp_peak = p["numerics.slip_sharpness"], p["numerics.peak_sharpness"]

    kr, rho, cp = (p[f"thermal.tread_{q}"] for q in ("conductivity", "density", "specific_heat"))
    # the grid is computed in float64 and then rounded, as the package does
    cells = graded_cells(n_z, float(p["numerics.depth"]), float(p["numerics.dz0"])).astype(dtype)
    cap = rho * cp * cells  # heat capacity per unit area [J/(m^2 K)]
    link = kr / (0.5 * (cells[:-1] + cells[1:]))
    tops = np.concatenate([np.zeros(1, dtype), np.cumsum(cells)[:-1]])
    weights = np.clip(p["thermal.report_depth"] - tops, 0.0, cells) / p["thermal.report_depth"]
    arc = 2.0 * math.pi * big_r / n_theta
    circumference = 2.0 * math.pi * big_r
    # the static footprint: the strip width of a column, and the criterion's window length
    static = _patch((m * (1.0 - p["gear.lift_fraction"]) + mw) * G, p, fm)
    strip = p["thermal.band_width"] if p["thermal.band_width"] > 0 else static[2]
    report_length = p["thermal.report_length"] if p["thermal.report_length"] > 0 else static[1]
    e_runway = fm.sqrt(
        p["thermal.runway_conductivity"]
        * p["thermal.runway_density"]
        * p["thermal.runway_specific_heat"]
    )
    e_tread = fm.sqrt(kr * rho * cp)
    water = _Water(p, _dry_peak(p, friction_model, fm), fm)
    # the gear's fore-aft mode (docs/model.md §21): x aft of the unloaded axle, u = x'
    elastic = p.get("gear.fore_aft_model", "rigid") == "elastic"
    if elastic and water.on:
        raise NotImplementedError("the NumPy reference covers the elastic gear on a dry runway")
    w_x = 2.0 * math.pi * p["gear.fore_aft_frequency"]
    m_x = p["gear.fore_aft_mass_factor"] * mw
    k_x, c_x = m_x * w_x * w_x, 2.0 * p["gear.fore_aft_damping_ratio"] * m_x * w_x
    x = u = 0.0
    e_water = fm.sqrt(0.598 * 998.0 * 4182.0)

    def radius(deflection):
        return big_r if rigid else big_r - max(deflection, 0.0) / 3.0

    def load_of(d, vd):
        return max(kt * d + ct * vd, 0.0) if d > 0 else 0.0

    y = d = 0.0
    vy = vd = p["sink_rate"]
    omega = p["prespin"] * v / big_r
    phi = 0.0
    slip = abs(v - big_r * omega) / v
    t0 = p["t_tread0"]
    field = np.full((n_z, n_theta), t0, dtype)
    columns = np.arange(n_theta, dtype=dtype)
    out = dict(
        peak_load_n=0.0, time_of_peak_load_s=0.0, max_omega_rad_s=omega, min_omega_rad_s=omega,
        max_slip=slip, full_skid_time_s=0.0 if slip < FULL_SKID else math.nan, skid_time_s=0.0,
        smooth_skid_time_s=0.0, slip_distance_m=0.0, friction_energy_j=0.0, bounced=False,
        peak_temp_c=t0, time_of_peak_temp_s=0.0, peak_surface_temp_c=t0, tread_energy_j=0.0,
        convection_loss_j=0.0, wear_g=0.0, peak_wear_rate_g_s=0.0, hydroplaning_time_s=0.0,
        peak_drag_n=0.0, time_of_peak_drag_s=0.0, drag_ratio_at_peak_drag=0.0,
        peak_spring_back_n=0.0, time_of_peak_spring_back_s=0.0, max_fore_aft_deflection_m=0.0,
    )  # fmt: skip
    load_at_peak_drag = load_of(d, vd)
    lse_max, lse_sum, hot = t0, 0.0, t0
    step = 0
    for _ in range(n_thermal):
        heat = area_dt = length_dt = slip_work = 0.0
        phi_start = phi
        for _ in range(every):
            time = step * dt
            load = load_of(d, vd)
            strut = k * (y - d) + c * (vy - vd)
            r_e = radius(d)
            vy += dt * (weight - strut) / m
            vd += dt * (G + (strut - load) / mw)
            y += dt * vy
            d += dt * vd
            ground = v - u  # the axle's ground speed
            f, df = _friction(ground - r_e * omega, p, friction_model, fm)
            if water.on:  # the product rule on W f, its slope clipped at 0 as the package's
                w, dw = water.factor(v - r_e * omega)
                _, df_raw = _friction_raw(v - r_e * omega, p, friction_model, fm)
                f, df = w * f, max(w * df_raw + dw * f, 0.0)
            if elastic:  # the slip speed's change is joint in omega and u
                restoring = k_x * x + c_x * u
                compliance = r_e * r_e / inertia + 1.0 / m_x
                d_slip = -dt * (load * f * compliance + r_e * torque / inertia - restoring / m_x)
                force = load * (f + df * d_slip / (1.0 + dt * load * compliance * df))
                d_omega = dt * (force * r_e + torque) / inertia
                u_new = u + dt * (force - restoring) / m_x
                x += dt * u_new
                u_mid, u = 0.5 * (u + u_new), u_new
                drag = k_x * x + c_x * u
                out["max_fore_aft_deflection_m"] = max(out["max_fore_aft_deflection_m"], abs(x))
            else:
                d_omega = dt * (load * f * r_e + torque) / (inertia + dt * load * r_e * r_e * df)
                force = load * (f - df * r_e * d_omega)
                u_mid, drag = 0.0, force
            omega_mid = omega + 0.5 * d_omega
            omega += d_omega
            vs_mid = v - u_mid - r_e * omega_mid
            area, length, _ = _patch(load, p, fm)
            new_slip = abs(v - u - radius(d) * omega) / (v - u)
            if drag > out["peak_drag_n"]:
                out["peak_drag_n"], out["time_of_peak_drag_s"] = drag, time
                load_at_peak_drag = load
            if -drag > out["peak_spring_back_n"]:
                out["peak_spring_back_n"], out["time_of_peak_spring_back_s"] = -drag, time
            if load > out["peak_load_n"]:
                out["peak_load_n"], out["time_of_peak_load_s"] = load, time
            out["max_omega_rad_s"] = max(out["max_omega_rad_s"], omega)
            out["min_omega_rad_s"] = min(out["min_omega_rad_s"], omega)
            out["max_slip"] = max(out["max_slip"], new_slip)
            if fm.isnan(out["full_skid_time_s"]) and slip >= FULL_SKID > new_slip:
                out["full_skid_time_s"] = _crossing(time, dt, slip, new_slip, FULL_SKID)
            if slip >= SETTLED > new_slip:
                out["skid_time_s"] = _crossing(time, dt, slip, new_slip, SETTLED)
            out["smooth_skid_time_s"] += dt / (1.0 + fm.exp(-(new_slip - SETTLED) / sharp_slip))
            out["slip_distance_m"] += dt * abs(vs_mid)
            power = max(force * vs_mid, 0.0)  # friction only dissipates
            out["friction_energy_j"] += dt * power
            out["bounced"] |= d <= 0
            heat += dt * power
            area_dt += dt * area
            length_dt += dt * length
            slip_work += dt * load * water.factor(vs_mid)[0] * abs(vs_mid)
            if water.on and water.lift(vs_mid)[0] >= 1.0:
                out["hydroplaning_time_s"] += dt
            phi += dt * omega_mid
            slip = new_slip
            step += 1

        # one tread step with the means over the interval
        area, length = area_dt / dt_th, length_dt / dt_th
        flux = heat / dt_th / area if area != 0 else 0.0
        half = 0.5 * min(length, 0.5 * circumference)
        low, travel = min(phi_start, phi), big_r * abs(phi - phi_start)
        start = (big_r * low + 0.5 * circumference) % circumference + arc * columns
        start = np.where(start >= circumference, start - circumference, start)
        start -= 0.5 * circumference
        overlap = _mean_overlap(start, travel, arc, half)
        total = overlap.sum()
        share = overlap / total if total != 0 else np.zeros(n_theta, dtype)
        under = area * share / (arc * strip)  # share of each column's strip under the patch
        e_counter, h_out, t_out = e_runway, p["thermal.h_air"], p["t_air"]
        if water.on:  # the film holds the tread off the runway on the lift's share
            held = min(water.lift(v - radius(d) * omega)[0], 1.0)
            e_counter = (1.0 - held) * e_runway + held * e_water
            h_w = p["thermal.h_water"]
            h_out, t_out = h_w / (1.0 + h_w * cells[0] / (2.0 * kr)), p["t_runway"]
        if partition == "fixed":
            source, uptake = under * p["thermal.eta"] * flux, np.zeros(n_theta, dtype)
        elif partition == "effusivity":
            source = under * flux * e_tread / (e_tread + e_counter)
            uptake = np.zeros(n_theta, dtype)
        else:
            resistance = fm.sqrt(max(length / v, 0.0)) / (0.5 * math.sqrt(math.pi) * e_counter)
            conductance = 1.0 / (resistance + cells[0] / (2.0 * kr))
            source = under * conductance * (flux * resistance + p["t_runway"])
            uptake = under * conductance
        convection = h_out * (1.0 - overlap / arc) * (field[0] - t_out)
        down = link[:, None] * (field[:-1] - field[1:])
        new = field.copy()
        new[:-1] -= dt_th * down / cap[:-1, None]
        new[1:] += dt_th * down / cap[1:, None]
        # surface cell: explicit in the field, its runway uptake at the step's mean temperature
        gain = source - convection - 0.5 * uptake * field[0]
        new[0] = (new[0] + dt_th * gain / cap[0]) / (1.0 + 0.5 * dt_th * uptake / cap[0])
        into = source - 0.5 * uptake * (field[0] + new[0])
        field = new
        surface = field[0] + (into - convection) * cells[0] / (2.0 * kr)
        reported = _window_mean(weights @ field, 0.5 * report_length / arc)
        hottest = reported.max()
        worn = rho * p["wear.archard_k"] * slip_work / _shore_hardness_pa(hot, p)
        new_max = max(lse_max, hottest)
        lse_sum = (
            lse_sum * fm.exp((lse_max - new_max) / sharp_peak)
            + np.exp((reported - new_max) / sharp_peak).sum()
        )
        lse_max = new_max
        if hottest > out["peak_temp_c"]:
            out["peak_temp_c"], out["time_of_peak_temp_s"] = hottest, step * dt
        out["peak_surface_temp_c"] = max(out["peak_surface_temp_c"], surface.max())
        out["tread_energy_j"] += dt_th * arc * strip * into.sum()
        out["convection_loss_j"] += dt_th * arc * strip * convection.sum()
        out["wear_g"] += 1e3 * worn
        out["peak_wear_rate_g_s"] = max(out["peak_wear_rate_g_s"], 1e3 * worn / dt_th)
        hot = hottest

    final_load = load_of(d, vd)
    out["load_peaked"] = final_load < out["peak_load_n"]
    out["drag_ratio_at_peak_drag"] = (
        out["peak_drag_n"] / load_at_peak_drag if load_at_peak_drag != 0 else 0.0
    )
    if final_load > out["peak_load_n"]:
        out["peak_load_n"], out["time_of_peak_load_s"] = final_load, step * dt
    settled = slip < SETTLED
    if not settled:
        out["skid_time_s"] = math.nan
    out["full_skid_distance_m"] = v * out["full_skid_time_s"]
    out["skid_distance_m"] = v * out["skid_time_s"]
    out["smooth_peak_temp_c"] = lse_max + sharp_peak * fm.log(lse_sum)
    out["final_omega_rad_s"], out["final_slip"] = omega, slip
    out["tread_heat_stored_j"] = arc * strip * float(((field - t0) * cap[:, None]).sum())
    # one rigid wheel: the tread ring is the rim
    out["max_omega_ring_rad_s"] = out["max_omega_rad_s"]
    out["min_omega_ring_rad_s"] = out["min_omega_rad_s"]
    out["max_slip_ring"] = out["max_slip"]
    out["peak_side_force_n"] = out["lateral_friction_energy_j"] = 0.0  # a straight wheel
    out["contact_time_s"] = 0.0  # one axle: it lands at t = 0
    # no decomposition: the rubber lost is the wear
    out["decomposed_g"] = out["max_decomposed_depth_um"] = out["decomposition_heat_j"] = 0.0
    out["rubber_lost_g"] = out["wear_g"]
    finite = bool(np.isfinite(omega)) and bool(np.isfinite(field).all())
    slipping = "not_settled"
    if water.on and water.lift(v - radius(d) * omega)[0] >= 1.0:
        slipping = "hydroplaning"
    out["status"] = ("ok" if settled else slipping) if finite else "nan"
    return out

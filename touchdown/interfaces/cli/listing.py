"""The commands that list what the package holds (`touchdown params`, `touchdown aircraft`):
pure Python over the registry, the presets and the aircraft library, so they answer without
loading JAX.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.registry import REGISTRY
from touchdown.inputs import aircraft as library
from touchdown.inputs.presets import check_preset_aircraft, load_preset


def _aircraft(args) -> str:
    """The aircraft library: one row per aircraft (``--format json`` adds the sources)."""
    rows = [library.summary(library.load(name)) for name in library.names()]
    if args.fmt == "json":
        return json.dumps(rows, indent=2)
    if args.fmt == "markdown":
        lines = [
            "| aircraft | name | main wheels (groups: wheels x load share) | tyre | pressure "
            "[psi] | MLW [kg] | per wheel [kg] | V_ref [kt] | touchdown [m/s] | I [kg m²] |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            lines.append(
                f"| `{r['aircraft']}` | {r['name']} | {r['main_wheels']} ({r['groups']}) | "
                f"{r['tyre']} | {r['pressure_psi']:g} | {r['landing_mass_kg']:,.0f} | "
                f"{r['mass_per_wheel_kg']:,.0f} | {r['v_ref_kt']:g} | "
                f"{r['touchdown_speed_m_s']:.1f} | {r['inertia_kg_m2']:.1f} |"
            )
        return "\n".join(lines)
    frame = pd.DataFrame(rows).drop(columns=["estimated", "sink_rate_m_s"])
    frame["sources"] = [len(r["sources"]) for r in rows]
    return frame.to_string(index=False) + "\n(sources: --format json)"


def _params(args) -> str:
    """Every parameter with the value a run on ``--preset`` uses, the registry's default beside
    it where the preset changes it, and the unit, the allowed range and the plausible one."""
    aircraft = library.load(args.aircraft)
    check_preset_aircraft(args.preset, [aircraft.key])
    hardware = library.hardware(aircraft)
    physics = load_preset(args.preset)
    preset = {**hardware, **physics}
    rows = []
    for name, (_, _, spec) in REGISTRY.items():
        rows.append(
            {
                "name": name,
                "value": preset.get(name, spec.default),
                "registry_default": spec.default,
                "from_preset": name in physics,
                "from_aircraft": name in hardware and name not in physics,
                "unit": spec.unit,
                "allowed": spec.range_text(),
                "plausible": spec.plausible_text(),
                "static": spec.static,
                "description": spec.doc,
            }
        )
    if args.fmt == "json":
        return json.dumps(rows, indent=2)
    if args.fmt == "markdown":
        lines = [
            f"| dotted name | {args.preset} | registry default | unit | allowed | plausible "
            "| static | meaning |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            unit = "" if r["unit"] in ("", "-") else r["unit"]
            static = "yes" if r["static"] else ""
            changed = r["from_preset"] or r["from_aircraft"]
            changed = changed and r["value"] != r["registry_default"]
            default = _shown(r["registry_default"]) if changed else ""
            lines.append(
                f"| `{r['name']}` | {_shown(r['value'])} | {default} | {unit} | {r['allowed']} "
                f"| {r['plausible']} | {static} | {r['description']} |"
            )
        return "\n".join(lines)
    frame = pd.DataFrame(rows)
    changed = (frame["from_preset"] | frame["from_aircraft"]) & (
        frame["value"] != frame["registry_default"])  # fmt: skip
    frame["registry_default"] = np.where(changed, frame["registry_default"], "")
    header = (f"values of preset {args.preset!r} on aircraft {args.aircraft!r} (registry_default: "
              "where they change it)")  # fmt: skip
    return header + "\n" + frame.drop(columns=["from_preset", "from_aircraft"]).to_string(
        index=False)  # fmt: skip


def _shown(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


#: each command's handler: its parsed arguments -> the text it prints
HANDLERS = {"params": _params, "aircraft": _aircraft}

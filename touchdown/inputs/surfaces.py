"""Named runway surfaces: Burckhardt friction constants and runway material (docs/model.md §7).

C1-C3 are Burckhardt's fits (the dry-asphalt triple is what the thesis calls "dry concrete"); the
speed-decay constant C4 was fitted to car tyres and defaults to 0 for aircraft (NASA TR R-20 shows
no strong speed effect on dry runways). The runway material selects the runway's thermal
properties unless the user sets ``thermal.runway_*`` explicitly.
"""

from __future__ import annotations

from types import MappingProxyType

#: material -> (conductivity W/(m K), density kg/m^3, specific heat J/(kg K)), docs/model.md §3
RUNWAY_MATERIALS = MappingProxyType(
    {
        "concrete": (1.4, 2300.0, 880.0),
        "asphalt": (1.0, 2300.0, 920.0),
    }
)

#: surface -> (C1, C2, C3, material)
SURFACES = MappingProxyType(
    {
        "dry_asphalt": (1.2801, 23.99, 0.52, "asphalt"),
        "wet_asphalt": (0.857, 33.822, 0.347, "asphalt"),
        "dry_concrete": (1.1973, 25.168, 0.5373, "concrete"),
        "cobblestone_dry": (1.3713, 6.4565, 0.6691, "concrete"),
        "cobblestone_wet": (0.4004, 33.708, 0.1204, "concrete"),
        "snow": (0.1946, 94.129, 0.0646, "concrete"),
        "ice": (0.05, 306.39, 0.0, "concrete"),
    }
)


def surface_values(surface: str) -> dict[str, float]:
    """Dotted-name values implied by a surface (friction C1-C3 and runway material)."""
    c1, c2, c3, material = SURFACES[surface]
    k, rho, c = RUNWAY_MATERIALS[material]
    return {
        "friction.c1": c1,
        "friction.c2": c2,
        "friction.c3": c3,
        "thermal.runway_conductivity": k,
        "thermal.runway_density": rho,
        "thermal.runway_specific_heat": c,
    }

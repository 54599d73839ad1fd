"""Names, values and presets: the checks every input passes, the named presets (``[meta] base``
chains) and parameter files. Pure Python over the registry: ``touchdown params`` reads presets
without loading JAX or pandas.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from touchdown.core.errors import InputError
from touchdown.core.registry import REGISTRY
from touchdown.core.spec import Spec
from touchdown.inputs import aircraft as library
from touchdown.inputs.surfaces import SURFACES

#: the scenario inputs that are not registry parameters: names of a runway surface, an aircraft
#: and its gear group ("" = the one the aircraft simulates), and the speed over the aircraft's
#: nominal touchdown speed (a row gives it instead of ``speed``)
TEXT_INPUTS = ("surface", "aircraft", "gear_group")
SPEED_RATIO = "speed_ratio"


def known_names() -> tuple[str, ...]:
    return tuple(REGISTRY) + TEXT_INPUTS + (SPEED_RATIO,)


def check_name(name: str, where: str = "") -> None:
    """Raise :class:`InputError` for an unknown parameter name, suggesting close ones."""
    if name in REGISTRY or name in TEXT_INPUTS or name == SPEED_RATIO:
        return
    close = difflib.get_close_matches(name, known_names(), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    raise InputError(f"{where}unknown parameter {name!r}{hint}; see `docs/model.md` for the list")


def check_value(name: str, value: Any, where: str = "") -> None:
    """Raise :class:`InputError` if ``value`` is not allowed for parameter ``name``."""
    check_name(name, where)
    if name == "surface":
        if value not in SURFACES:
            raise InputError(
                f"{where}surface = {value!r} is not allowed: must be one of {', '.join(SURFACES)}"
            )
        return
    if name == "aircraft":
        try:
            library.load(value)
        except InputError as err:
            raise InputError(f"{where}{err}") from None
        return
    if name == "gear_group":
        if not isinstance(value, str):
            raise InputError(f"{where}gear_group = {value!r} is not allowed: must be a group name")
        return
    if name == SPEED_RATIO:
        problem = SPEED_RATIO_SPEC.check(value)
    else:
        problem = REGISTRY[name][2].check(value)
    if problem:
        raise InputError(where + problem)


#: the allowed range of ``speed_ratio``
SPEED_RATIO_SPEC = Spec(SPEED_RATIO, 1.0, "-", "ground speed / the aircraft's touchdown speed",
                        0.0, 2.0, lo_open=True)  # fmt: skip


def check_scalar(name: str, value: Any, low: float, high: float, *, open_low=False) -> float:
    """A solver option in [low, high] (or (low, high]), as a float; else :class:`InputError`."""
    left = "(" if open_low else "["
    allowed = f"must be in {left}{low:g}, {high:g}]"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number: {allowed}") from None
    below = number <= low if open_low else number < low
    if not math.isfinite(number) or below or number > high:
        raise InputError(f"{name} = {value!r} is not allowed: {allowed}")
    return number


def check_count(name: str, value: Any, low: int, high: int) -> int:
    """A solver option that is an integer in [low, high]; else :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InputError(
            f"{name} = {value!r} is not allowed: must be an integer in [{low}, {high}]"
        )
    return value


# --- presets and parameter files ---------------------------------------------------------------

#: `default` is what users get: the fitted transferable physics (docs/model.md §16), on the row's
#: aircraft's hardware (docs/model.md §17)
PRESET_ALIASES = {"default": "physics"}
#: presets renamed: the old name is refused with the new one
RENAMED_PRESETS = {
    "b747-400-calibrated": "is now called 'b747-400-fe'",
    "b747-400": "is now the aircraft 'b747-400' (the default aircraft; --aircraft) with the "
    "preset 'default' (the fitted physics)",
}


def preset_names() -> tuple[str, ...]:
    files = resources.files("touchdown") / "data" / "presets"
    names = sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))
    return tuple(names) + tuple(PRESET_ALIASES)


def preset_chain(name: str) -> list[tuple[str, dict[str, Any]]]:
    """A preset's TOML tables and those of the presets it builds on (``[meta] base``), base
    first: ``[(name, parsed file), ...]``."""
    chain: list[tuple[str, dict[str, Any]]] = []
    while name is not None:
        real = PRESET_ALIASES.get(name, name)
        if real in RENAMED_PRESETS:
            raise InputError(
                f"preset = {name!r} {RENAMED_PRESETS[real]} (docs/model.md §16)"
            )
        path = resources.files("touchdown") / "data" / "presets" / f"{real}.toml"
        if not path.is_file():
            raise InputError(
                f"preset = {name!r} is not known: must be one of {', '.join(preset_names())}"
            )
        if any(real == seen for seen, _ in chain):
            raise InputError(f"preset {real!r}: its [meta] base chain loops back to itself")
        data = tomllib.loads(path.read_text())
        chain.insert(0, (real, data))
        name = data.get("meta", {}).get("base")
    return chain


def load_preset(name: str) -> dict[str, Any]:
    """Values of a named preset (dotted name -> value), over those of its ``[meta] base``."""
    values: dict[str, Any] = {}
    for real, data in preset_chain(name):
        values.update(flatten_toml(data, f"preset {real!r}: "))
    return values


def load_param_file(path: str | Path) -> dict[str, Any]:
    """Values of a TOML parameter file: top-level scenario inputs and ``[group]`` tables of the
    dotted names (``[gear] wheel_mass = 184.4``). ``[meta]`` (fit records) and ``[uncertainty]``
    (ranges of estimated values, read by :mod:`touchdown.execution.uncertainty`) are not values."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"parameter file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"parameter file {str(path)!r} is not valid TOML: {err}") from None
    return flatten_toml(data, f"{path}: ")


def flatten_toml(data: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The dotted values of a parsed preset or parameter file (not its ``[meta]`` or
    ``[uncertainty]``), each checked (``where`` starts the error message)."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if key in ("meta", "uncertainty"):
            continue
        if isinstance(value, Mapping):
            for sub, inner in value.items():
                flat[f"{key}.{sub}"] = inner
        else:
            flat[key] = value
    for name, value in flat.items():
        check_value(name, value, where)
    return flat


def preset_aircraft(preset: str) -> str | None:
    """The aircraft a preset is bound to (``[meta] aircraft`` of it or its bases), or None."""
    bound = None
    for _, data in preset_chain(preset):
        bound = data.get("meta", {}).get("aircraft", bound)
    return bound


def check_preset_aircraft(preset: str, aircraft: list[str]) -> None:
    """Refuse a preset bound to one aircraft (``[meta] aircraft``) on rows of another."""
    bound = preset_aircraft(preset)
    other = [key for key in aircraft if bound is not None and key != bound]
    if other:
        raise InputError(
            f"preset = {preset!r} is the FE-equivalent set-up of aircraft {bound!r} (its "
            f"fitted wheel and footprint are that wheel's): it runs only with aircraft = "
            f"{bound!r}, not {other[0]!r} (docs/model.md §16)"
        )

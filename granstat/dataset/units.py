"""Units of a contact dataset read from a file: known units converted to SI, unknown ones refused.

Every variable of the schema (:mod:`granstat.dataset.schema`) has one SI unit
(N, m, kg, s, m^3, ...).  A netCDF file written by another tool may say
``units = "kN"`` on ``normal_force`` or ``"mm"`` on the positions:
:func:`to_si` multiplies such a variable by the factor to its SI unit and
sets ``units`` to it (``units_converted_from`` keeps what the file said), so
that nothing downstream ever computes across units.  A unit it does not know
is an :class:`~granstat.InputError` naming the variable, the unit and the
file; a value that overflows in the conversion is refused as such.
"""

from __future__ import annotations

import re

import numpy as np
import xarray as xr

from granstat.dataset.schema import CONTACT_VARIABLES, PARTICLE_VARIABLES, SNAPSHOT_VARIABLES
from granstat.errors import InputError

__all__ = ["SI_FACTORS", "si_factor", "to_si"]

#: Factor to the SI unit, per SI unit: the spellings granstat knows.
SI_FACTORS: dict[str, dict[str, float]] = {
    "N": {"N": 1.0, "newton": 1.0, "newtons": 1.0, "kN": 1e3, "MN": 1e6, "mN": 1e-3, "uN": 1e-6, "µN": 1e-6,
          "μN": 1e-6, "nN": 1e-9, "dyn": 1e-5, "lbf": 4.4482216152605, "kg m s-2": 1.0, "kg m/s^2": 1.0},
    "m": {"m": 1.0, "meter": 1.0, "metre": 1.0, "meters": 1.0, "metres": 1.0, "km": 1e3, "cm": 1e-2,
          "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6, "micron": 1e-6, "nm": 1e-9, "in": 0.0254,
          "inch": 0.0254},
    "kg": {"kg": 1.0, "kilogram": 1.0, "g": 1e-3, "gram": 1e-3, "mg": 1e-6, "ug": 1e-9, "µg": 1e-9, "t": 1e3,
           "lb": 0.45359237},
    "s": {"s": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9, "min": 60.0,
          "h": 3600.0},
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N/m^2": 1.0, "N m-2": 1.0, "bar": 1e5},
    "N/m": {"N/m": 1.0, "N m-1": 1.0, "kN/m": 1e3, "N/mm": 1e3},
    "1": {"1": 1.0, "": 1.0, "-": 1.0, "none": 1.0, "dimensionless": 1.0},
}
_POWER = re.compile(r"^\s*([A-Za-zµμ]+)\s*(?:\^|\*\*)?\s*([23])\s*$")


def si_factor(unit: str, si: str) -> float | None:
    """The factor from ``unit`` to the SI unit ``si`` (``"mm"`` to ``"m"``: 1e-3), or None if unknown.

    Areas and volumes (``si`` = ``"m^2"``, ``"m^3"``) take a length to a power:
    ``mm^3``, ``cm3``, ``mm**2``.
    """
    text = " ".join(str(unit).split())
    if text == si:
        return 1.0
    if si in ("m^2", "m^3"):
        power = int(si[-1])
        match = _POWER.match(text)
        if match and int(match.group(2)) == power and match.group(1) in SI_FACTORS["m"]:
            return SI_FACTORS["m"][match.group(1)] ** power
        if text in (f"m{power}", f"m**{power}", f"m {power}"):
            return 1.0
        return None
    table = SI_FACTORS.get(si)
    if table is None:
        return None
    return table.get(text)


def _schema_units() -> dict[str, str]:
    units = {}
    for table in (CONTACT_VARIABLES, SNAPSHOT_VARIABLES, PARTICLE_VARIABLES):
        units.update({name: unit for name, (_, unit, _) in table.items()})
    return units


def to_si(ds: xr.Dataset, file: str | None = None) -> xr.Dataset:
    """``ds`` with every schema variable in its SI unit: converted where the file used another known unit.

    ``box_volume`` may be an area (m^2, a 2D pack) or a volume (m^3).  A
    variable without ``units`` is left to :func:`~granstat.dataset.validate`
    (which refuses it).  Returns ``ds`` itself when nothing needed converting.

    Raises
    ------
    granstat.InputError
        A unit granstat does not know (naming the variable, the unit and the
        SI unit expected), or values that overflow when converted.
    """
    schema = _schema_units()
    changed = {}
    for name, variable in ds.variables.items():
        si = schema.get(name)
        if si is None or "units" not in variable.attrs:
            continue
        unit = variable.attrs["units"]
        if not isinstance(unit, str):
            raise InputError(f"the units of {name!r} must be a string, got {unit!r}", file=file, parameter=name)
        candidates = ("m^3", "m^2") if name == "box_volume" else (si,)
        factor = target = None
        for option in candidates:
            factor = si_factor(unit, option)
            if factor is not None:
                target = option
                break
        if factor is None:
            known = sorted(SI_FACTORS.get(si, {}))[:12] if si not in ("m^2", "m^3") else ["m^3", "mm^3", "cm^3"]
            raise InputError(f"{name!r} is in units {unit!r}, which granstat does not know; it needs {si} "
                             f"(or one of {', '.join(k for k in known if k)})", file=file, parameter=name)
        if factor == 1.0:
            if unit != target:
                changed[name] = variable.copy(deep=False)
                changed[name].attrs = {**variable.attrs, "units": target}
            continue
        if variable.dtype.kind not in "f":
            raise InputError(f"{name!r} is in {unit!r} but stored as {variable.dtype}: granstat converts only "
                             f"float variables to {target}", file=file, parameter=name)
        with np.errstate(over="ignore", invalid="ignore"):
            data = variable.data * factor
        if not hasattr(data, "dask"):
            before = np.isfinite(np.asarray(variable.values))
            after = np.isfinite(np.asarray(data))
            overflow = before & ~after
            if overflow.any():
                raise InputError(f"{name!r}: {int(overflow.sum())} value(s) overflow when converted from {unit} to "
                                 f"{target} (the first at position {int(np.flatnonzero(overflow.ravel())[0])})",
                                 file=file, parameter=name)
        converted = variable.copy(deep=False, data=data)
        converted.attrs = {**variable.attrs, "units": target, "units_converted_from": unit}
        converted.encoding = {}
        changed[name] = converted
    if not changed:
        return ds
    out = ds.copy(deep=False)
    for name, variable in changed.items():
        if name in ds.coords:
            out = out.assign_coords({name: variable})
        else:
            out[name] = variable
    return out

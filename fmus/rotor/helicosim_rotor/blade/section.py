"""Blade section properties: uniform shorthand or a `[[rotor.blade.sections]]` table.

Supplies what the element integrals of Xiong & Yu need at each Gauss point:
the stiffness form of Appendix B (EA, EI_flap, EI_lag, GJ, tension-centre offsets),
the section mass integrals of the kinetic energy (eqs. 8-12: m, c.g. offsets,
mass moments of inertia), and the pretwist theta(x), theta'(x) of eq. 2.

Section axes: eta chordwise (+ toward the leading edge), xi normal to the chord
(+ up at zero pitch); origin at the elastic axis. Conventions:
- `cg_offset`, `cg_offset_normal`: c.g. (eta, xi) from the elastic axis [m];
- `tc_offset`, `tc_offset_normal`: tension (modulus-weighted area) centre [m];
- `EI_flap` = int E xi^2, `EI_lag` = int E eta^2, both about the tension centre;
- mass radii of gyration about the c.g., principal axes along chord/normal:
  `km1` (flapwise, normal to the chord, int rho xi^2 = m km1^2), `km2` (chordwise,
  int rho eta^2 = m km2^2), `km` polar (km^2 = km1^2 + km2^2). Give any two, or
  `km` alone (then km1 = 0, thin section);
- `ka`: polar radius of gyration of the modulus-weighted area about the tension
  centre (trapeze effect). Default: ka = km;
- `twist` in a table: built-in twist angle at the station [rad] (pitch at the
  bearing is added by the controls); uniform shorthand: twist = theta_tw per r/R,
  i.e. theta_b(r) = theta_tw r / R.
Between stations every property is linearly interpolated; beyond the first/last
station it is held constant. theta' is the slope of the piecewise-linear twist.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..fmi import InputError

PROPERTY_KEYS = ("mass_per_length", "EI_flap", "EI_lag", "GJ", "EA", "km", "km1", "km2", "ka",
                 "cg_offset", "cg_offset_normal", "tc_offset", "tc_offset_normal", "chord", "twist")
POSITIVE = ("mass_per_length", "EI_flap", "EI_lag", "GJ", "EA")
NONNEGATIVE = ("km", "km1", "km2", "ka", "chord")
GYRATION = ("km", "km1", "km2", "ka")


# bad blade/root input is an InputError naming the rotor parameter (table entry) at fault
SOURCE = "rotor parameter"


@dataclass
class GaussSections:
    """Section data at points (arrays of one shape), in the element's stiffness/mass form."""
    r: np.ndarray          # radial station from the shaft axis [m]
    mass: np.ndarray       # m [kg/m]
    EA: np.ndarray
    EA_eA: np.ndarray      # EA * chordwise tension-centre offset
    EA_eX: np.ndarray      # EA * normal tension-centre offset
    D11: np.ndarray        # int E eta^2 about the elastic axis = EI_lag + EA eA^2
    D22: np.ndarray        # int E xi^2 = EI_flap + EA eX^2
    D12: np.ndarray        # int E eta xi = EA eA eX
    EAkA2: np.ndarray      # int E (eta^2 + xi^2)
    GJ: np.ndarray
    theta: np.ndarray      # built-in pretwist [rad]
    theta_x: np.ndarray    # d theta / dx [rad/m]
    eg_eta: np.ndarray     # c.g. offsets [m]
    eg_xi: np.ndarray
    I_ee: np.ndarray       # int rho eta^2 about the elastic axis [kg m]
    I_xx: np.ndarray       # int rho xi^2
    I_ex: np.ndarray       # int rho eta xi
    chord: np.ndarray

    def take(self, mask_fn):
        return GaussSections(**{f.name: mask_fn(getattr(self, f.name)) for f in fields(self)})


def _num(key, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(SOURCE, key, f"expected a number, got {value!r}") from None
    if not np.isfinite(v):
        raise InputError(SOURCE, key, f"must be finite, got {value!r}")
    return v


class BladeSections:
    """Section properties as functions of the radial station r (m from the shaft axis).

    Build with `uniform(...)` or `table(rows, ...)`; evaluate with `at(r)`.
    """

    def __init__(self, stations: np.ndarray, values: dict[str, np.ndarray], twist_rate: float | None = None,
                 radius: float = 1.0):
        self.stations = np.asarray(stations, dtype=float)
        self.values = {k: np.asarray(v, dtype=float) for k, v in values.items()}
        self._twist_rate = twist_rate      # uniform shorthand: theta_tw / R [rad/m]
        self.radius = radius

    # -- constructors --------------------------------------------------------------
    @classmethod
    def uniform(cls, *, mass_per_length, EI_flap, EI_lag, GJ, EA, radius, twist=0.0, chord=0.0,
                km=None, km1=None, km2=None, ka=None, cg_offset=0.0, cg_offset_normal=0.0,
                tc_offset=0.0, tc_offset_normal=0.0, prefix="rotor.blade"):
        row = dict(mass_per_length=mass_per_length, EI_flap=EI_flap, EI_lag=EI_lag, GJ=GJ, EA=EA,
                   km=km, km1=km1, km2=km2, ka=ka, cg_offset=cg_offset, cg_offset_normal=cg_offset_normal,
                   tc_offset=tc_offset, tc_offset_normal=tc_offset_normal, chord=chord)
        vals = cls._complete_row({k: v for k, v in row.items() if v is not None}, prefix)
        vals["twist"] = 0.0
        radius = _num("rotor.radius", radius)
        obj = cls(np.array([0.0]), {k: np.array([v]) for k, v in vals.items()},
                  twist_rate=_num(f"{prefix}.twist", twist) / radius, radius=radius)
        return obj

    @classmethod
    def table(cls, rows, *, radius, defaults=None, prefix="rotor.blade.sections"):
        """rows: list of dicts with `r` and properties; a property missing from a row
        is taken from `defaults` (the uniform scalars) if given there, else it is an error."""
        if not isinstance(rows, (list, tuple)) or len(rows) == 0:
            raise InputError(SOURCE, prefix, "must be a non-empty list of tables")
        defaults = dict(defaults or {})
        rs, done = [], []
        for i, row in enumerate(rows):
            key = f"{prefix}[{i}]"
            if not isinstance(row, dict):
                raise InputError(SOURCE, key, "must be a table")
            unknown = set(row) - set(PROPERTY_KEYS) - {"r"}
            if unknown:
                raise InputError(SOURCE, f"{key}.{sorted(unknown)[0]}", "unknown key")
            if "r" not in row:
                raise InputError(SOURCE, f"{key}.r", "missing radial station")
            rs.append(_num(f"{key}.r", row["r"]))
            merged = {k: v for k, v in defaults.items() if k in PROPERTY_KEYS and v is not None}
            if any(k in row for k in GYRATION):
                # the radii of gyration are one set: a row that gives any of them takes
                # none from the uniform keys (they would contradict the row's own)
                for k in GYRATION:
                    merged.pop(k, None)
            merged.update(row)
            merged.pop("r")
            merged.setdefault("twist", 0.0)
            done.append(cls._complete_row(merged, key))
        rs = np.array(rs)
        if np.any(np.diff(rs) <= 0):
            raise InputError(SOURCE, prefix, "stations r must be strictly increasing")
        values = {k: np.array([d[k] for d in done]) for k in done[0]}
        return cls(rs, values, twist_rate=None, radius=_num("rotor.radius", radius))

    @staticmethod
    def _complete_row(row, prefix):
        out = {}
        for k in POSITIVE:
            if k not in row:
                raise InputError(SOURCE, f"{prefix}.{k}", "missing")
            out[k] = _num(f"{prefix}.{k}", row[k])
            if out[k] <= 0:
                raise InputError(SOURCE, f"{prefix}.{k}", f"must be > 0, got {row[k]!r}")
        for k in NONNEGATIVE:
            if k in row:
                v = _num(f"{prefix}.{k}", row[k])
                if v < 0:
                    raise InputError(SOURCE, f"{prefix}.{k}", f"must be >= 0, got {row[k]!r}")
                out[k] = v
        for k in ("cg_offset", "cg_offset_normal", "tc_offset", "tc_offset_normal", "twist"):
            out[k] = _num(f"{prefix}.{k}", row.get(k, 0.0))
        out.setdefault("chord", 0.0)
        km, km1, km2 = out.get("km"), out.get("km1"), out.get("km2")
        if km1 is None and km2 is None:
            km1, km2 = 0.0, (km or 0.0)
        elif km is not None and km1 is None:
            if km2 > km:
                raise InputError(SOURCE, f"{prefix}.km2", "must not exceed km")
            km1 = float(np.sqrt(km * km - km2 * km2))
        elif km is not None and km2 is None:
            if km1 > km:
                raise InputError(SOURCE, f"{prefix}.km1", "must not exceed km")
            km2 = float(np.sqrt(km * km - km1 * km1))
        else:
            km1, km2 = km1 or 0.0, km2 or 0.0
            if km is not None and abs(km * km - km1 * km1 - km2 * km2) > 1e-9 * max(km * km, 1e-30):
                raise InputError(SOURCE, f"{prefix}.km", "km^2 must equal km1^2 + km2^2")
        out["km1"], out["km2"] = km1, km2
        out["km"] = float(np.sqrt(km1 * km1 + km2 * km2))
        out["ka"] = out.get("ka", out["km"])
        return out

    # -- evaluation ------------------------------------------------------------------
    def raw(self, key, r):
        r = np.asarray(r, dtype=float)
        st, v = self.stations, self.values[key]
        if st.size == 1:
            return np.full(r.shape, v[0])
        return np.interp(r, st, v)

    def twist(self, r):
        """(theta_b(r), d theta_b / dr) built-in twist and its slope."""
        r = np.asarray(r, dtype=float)
        if self._twist_rate is not None:
            return self._twist_rate * r, np.full(r.shape, self._twist_rate)
        st, tw = self.stations, self.values["twist"]
        if st.size == 1:
            return np.full(r.shape, tw[0]), np.zeros(r.shape)
        slope = np.diff(tw) / np.diff(st)
        idx = np.clip(np.searchsorted(st, r, side="right") - 1, 0, st.size - 2)
        inside = (r >= st[0]) & (r <= st[-1])
        return np.interp(r, st, tw), np.where(inside, slope[idx], 0.0)

    def at(self, r) -> GaussSections:
        g = {k: self.raw(k, r) for k in self.values}
        m, EA = g["mass_per_length"], g["EA"]
        eA, eX = g["tc_offset"], g["tc_offset_normal"]
        eg, egx = g["cg_offset"], g["cg_offset_normal"]
        th, thx = self.twist(r)
        ka2 = g["ka"] ** 2 + eA ** 2 + eX ** 2
        return GaussSections(
            r=np.asarray(r, dtype=float), mass=m, EA=EA, EA_eA=EA * eA, EA_eX=EA * eX,
            D11=g["EI_lag"] + EA * eA ** 2, D22=g["EI_flap"] + EA * eX ** 2, D12=EA * eA * eX,
            EAkA2=EA * ka2, GJ=g["GJ"], theta=th, theta_x=thx, eg_eta=eg, eg_xi=egx,
            I_ee=m * (g["km2"] ** 2 + eg ** 2), I_xx=m * (g["km1"] ** 2 + egx ** 2), I_ex=m * eg * egx,
            chord=g["chord"])

"""Wind: the velocity of the air at a position and altitude, from a scenario's ``[weather.wind]``.

Model (steady: the wind does not change in time; docs/envelope_wind.md):

- ``speed`` and ``direction``: the same wind everywhere; with ``shear_exponent`` alpha its speed
  follows the power law W(h) = W_ref (h / h_ref)^alpha (the wind profile of the atmospheric
  surface layer, e.g. Peterson & Hennessey, J. Appl. Meteorology 17 (1978); alpha = 1/7 over
  open, level ground in neutral air), zero at the ground; the direction does not turn with
  height.
- ``levels``: a table of (altitude, speed, direction); the wind vector is interpolated linearly
  in altitude between levels and held constant below the first and above the last.
- ``file``: a gridded field, a CSV or Parquet table with columns ``x``, ``y`` (m, the scenario's
  plane), optionally ``altitude`` (m), and ``u``, ``v`` (m/s, the air's velocity towards east
  and north, as gridded weather data give it). The points must form a full regular grid (every
  combination of the distinct x, y and altitude values exactly once); the field is linear
  between grid points (scipy's RegularGridInterpolator) and held at the edge value outside.

Directions follow the meteorological convention: where the wind blows *from*, clockwise from
north; x is east and y north, so a wind of speed W from direction theta has the velocity
(-W sin theta, -W cos theta).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import pandas as pd
from scipy.interpolate import RegularGridInterpolator

from uamsim.errors import InputError

if TYPE_CHECKING:
    from uamsim.scenario import Scenario, Wind

FIELD = "weather.wind.file"


def velocity(speed: npt.ArrayLike, direction: npt.ArrayLike) -> np.ndarray:
    """Wind velocity (east, north) of a wind of ``speed`` from ``direction`` (rad, clockwise
    from north); shape (..., 2)."""
    s, d = np.asarray(speed, dtype=float), np.asarray(direction, dtype=float)
    return np.stack([-s * np.sin(d), -s * np.cos(d)], axis=-1)


def ground_speed(airspeed: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                 wind: np.ndarray) -> np.ndarray:
    """Ground speed along the unit vector (ux, uy) that gives ``airspeed`` in ``wind`` ((n, 2)
    east, north): the larger root of |s u - w| = V, s = w_along + sqrt(V^2 - w_cross^2); 0
    where the airspeed is 0 or cannot make way along u (below the crosswind, or the root
    negative: against a headwind stronger than it) - the aircraft then holds over the ground."""
    along = ux * wind[:, 0] + uy * wind[:, 1]
    cross2 = np.maximum(wind[:, 0] ** 2 + wind[:, 1] ** 2 - along**2, 0.0)
    v2 = np.asarray(airspeed, float) ** 2
    with np.errstate(invalid="ignore"):
        s = along + np.sqrt(v2 - cross2)
    return np.where((v2 > cross2) & (s > 0.0), s, 0.0)


@dataclass(frozen=True)
class WindField:
    """The wind of one scenario. ``at`` gives the velocity (east, north, m/s) at points."""

    uniform: bool          # the same at every (x, y): the velocity depends on altitude only
    max_speed: float       # the fastest wind anywhere (m/s): bounds ground speeds
    _base: np.ndarray      # (2,) velocity at the reference altitude (speed model)
    _shear: float | None
    _h_ref: float
    _levels: tuple[np.ndarray, np.ndarray] | None   # altitudes (k,), velocities (k, 2)
    _grid: RegularGridInterpolator | None
    _grid_axes: tuple[np.ndarray, ...] = ()
    _grid_has_altitude: bool = False

    def at(self, x: np.ndarray, y: np.ndarray, altitude: np.ndarray | float) -> np.ndarray:
        """Velocity (n, 2) at points (x, y, altitude); arrays broadcast together."""
        x, y, h = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float),
                                      np.asarray(altitude, float))
        if self._grid is not None:
            cols = [x, y, h] if self._grid_has_altitude else [x, y]
            pts = np.stack([np.clip(c, a[0], a[-1]) for c, a in
                            zip(cols, self._grid_axes, strict=True)], axis=-1)
            return self._grid(pts.reshape(-1, len(cols))).reshape(*x.shape, 2)
        if self._levels is not None:
            alts, vel = self._levels
            return np.stack([np.interp(h, alts, vel[:, 0]), np.interp(h, alts, vel[:, 1])],
                            axis=-1)
        if self._shear is None:
            return np.broadcast_to(self._base, (*h.shape, 2)).copy()
        scale = (np.maximum(h, 0.0) / self._h_ref) ** self._shear
        return scale[..., None] * self._base


def wind_field(sc: Scenario) -> WindField | None:
    """The scenario's wind, or None in calm air (InputError for a bad wind file)."""
    return field_of(sc.weather.wind, base=sc.base_dir, source=sc.source or "scenario")


def field_of(wind: Wind, base: Path | None = None,
             source: object = "scenario") -> WindField | None:
    """The wind of a ``[weather.wind]`` section, or None when it is calm."""
    if wind.file is not None:
        return _grid_field(wind.file, base, source)
    if wind.levels:
        alts = np.array([lv.altitude for lv in wind.levels])
        vel = velocity([lv.speed for lv in wind.levels], [lv.direction for lv in wind.levels])
        if not np.any(vel):
            return None
        return WindField(uniform=True, max_speed=float(np.hypot(*vel.T).max()),
                         _base=np.zeros(2), _shear=None, _h_ref=1.0, _levels=(alts, vel),
                         _grid=None)
    if wind.speed == 0.0:
        return None
    # the power law grows without bound: its largest speed is taken at 10 km, the top of the
    # altitudes a scenario may name
    top = wind.speed * ((10_000.0 / wind.reference_altitude) ** wind.shear_exponent
                        if wind.shear_exponent is not None else 1.0)
    return WindField(uniform=True, max_speed=float(max(top, wind.speed)),
                     _base=velocity(wind.speed, wind.direction), _shear=wind.shear_exponent,
                     _h_ref=wind.reference_altitude, _levels=None, _grid=None)


def _grid_field(file: str, base: Path | None, source: object) -> WindField:
    path = Path(file)
    if base is not None and not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise InputError(source, FIELD, f"wind file {path} not found")
    table = _read(path)
    need = {"x", "y", "u", "v"}
    missing = need - set(table.columns)
    if missing:
        raise InputError(path, None, f"missing column(s) {', '.join(sorted(missing))} "
                         "(a wind grid has x, y, [altitude,] u, v)")
    axes_cols = ["x", "y"] + (["altitude"] if "altitude" in table.columns else [])
    extra = set(table.columns) - need - {"altitude"}
    if extra:
        raise InputError(path, None, f"unknown column(s) {', '.join(sorted(extra))}")
    try:
        values = table[axes_cols + ["u", "v"]].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise InputError(path, None, "every value must be a number") from None
    if len(values) == 0:
        raise InputError(path, None, "no grid points")
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputError(path, f"row {row + 1}", "not a finite number")
    axes = [np.unique(values[:, k]) for k in range(len(axes_cols))]
    shape = tuple(a.size for a in axes)
    if int(np.prod(shape)) != len(values):
        raise InputError(path, None, f"not a regular grid: {len(values)} points, but the "
                         f"distinct {', '.join(axes_cols)} values make "
                         f"{' x '.join(map(str, shape))} = {int(np.prod(shape))}")
    idx = [np.searchsorted(a, values[:, k]) for k, a in enumerate(axes)]
    flat = np.ravel_multi_index(idx, shape)
    if np.unique(flat).size != flat.size:
        raise InputError(path, None, "a grid point is given more than once")
    uv = np.empty((*shape, 2))
    uv.reshape(-1, 2)[flat] = values[:, -2:]
    vel = uv.reshape(-1, 2)
    top = float(np.hypot(vel[:, 0], vel[:, 1]).max())
    if shape[0] == 1 and shape[1] == 1:  # the same at every (x, y): by altitude, or constant
        if len(shape) == 2 or shape[2] == 1:
            return WindField(uniform=True, max_speed=top, _base=vel[0].copy(), _shear=None,
                             _h_ref=1.0, _levels=None, _grid=None)
        return WindField(uniform=True, max_speed=top, _base=np.zeros(2), _shear=None,
                         _h_ref=1.0, _levels=(axes[2], vel), _grid=None)
    # an axis with a single value: the field does not vary along it (two equal slices)
    for k, a in enumerate(axes):
        if a.size == 1:
            axes[k] = np.array([a[0], a[0] + 1.0])
            uv = np.concatenate([uv, uv], axis=k)
    grid = RegularGridInterpolator(tuple(axes), uv, method="linear")
    return WindField(uniform=False, max_speed=top, _base=np.zeros(2), _shear=None, _h_ref=1.0,
                     _levels=None, _grid=grid, _grid_axes=tuple(axes),
                     _grid_has_altitude=len(axes) == 3)


def _read(path: Path) -> pd.DataFrame:
    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            return pd.read_parquet(path)
        if suffix == ".csv":
            return pd.read_csv(path, encoding="utf-8-sig")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read the wind grid: {exc}") from None
    raise InputError(path, None, "a wind grid is a .csv or .parquet file")

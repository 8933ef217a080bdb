"""Geodesy: the local plane about a geographic origin, and lengths on the WGS 84 ellipsoid.

uamsim's stages work in a flat local plane (x east, y north, metres). Real positions are
latitude/longitude on WGS 84 (EPSG:4326). :class:`LocalPlane` maps between them with an
azimuthal equidistant projection centred on the origin (PROJ ``aeqd``, through pyproj):
distances and azimuths *from the origin* are exact; a distance between two other points is
stretched by about (r / R)^2 / 6 at a distance r from the origin (R = 6371 km: 1e-5 at 50 km,
so a city-sized scenario stays within centimetres per kilometre). Lengths that must be exact
(a flown path, a straight line between two vertiports) are geodesics on the ellipsoid
(pyproj.Geod, Karney's algorithm), see :func:`distance` and :func:`path_length`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pyproj import Geod, Transformer

WGS84 = "EPSG:4326"
GEOD = Geod(ellps="WGS84")


def check_latlon(lat: np.ndarray, lon: np.ndarray) -> str | None:
    """Why these are not WGS 84 latitudes/longitudes in degrees, or None if they are."""
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    if not (np.isfinite(lat).all() and np.isfinite(lon).all()):
        return "latitude/longitude not finite"
    if lat.size and np.abs(lat).max() > 90.0:
        return f"latitude {lat[np.argmax(np.abs(lat))]:g} out of range [-90, 90] deg"
    if lon.size and np.abs(lon).max() > 180.0:
        return f"longitude {lon[np.argmax(np.abs(lon))]:g} out of range [-180, 180] deg"
    return None


@dataclass(frozen=True)
class LocalPlane:
    """The azimuthal equidistant plane about (``lat0``, ``lon0``) on WGS 84: x east, y north (m)."""

    lat0: float
    lon0: float
    _to: Transformer = field(init=False, repr=False, compare=False)
    _from: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "lat0", float(self.lat0))
        object.__setattr__(self, "lon0", float(self.lon0))
        problem = check_latlon(np.array([self.lat0]), np.array([self.lon0]))
        if problem:
            raise ValueError(f"origin: {problem}")
        crs = (f"+proj=aeqd +lat_0={self.lat0!r} +lon_0={self.lon0!r} +x_0=0 +y_0=0 "
               "+datum=WGS84 +units=m +no_defs")
        object.__setattr__(self, "_to", Transformer.from_crs(WGS84, crs, always_xy=True))
        object.__setattr__(self, "_from", Transformer.from_crs(crs, WGS84, always_xy=True))

    def forward(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) in metres of points given in degrees."""
        return _transform(self._to, lon, lat)

    def inverse(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lat, lon) in degrees of points given in metres of this plane."""
        lon, lat = _transform(self._from, x, y)
        return lat, lon


def _transform(tr: Transformer, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size == 1:  # pyproj reads a one-element array as a scalar (NumPy warns): pass floats
        p, q = tr.transform(float(a.ravel()[0]), float(b.ravel()[0]))
        return np.full(a.shape, p), np.full(b.shape, q)
    p, q = tr.transform(a, b)
    return np.asarray(p, dtype=float), np.asarray(q, dtype=float)


def distance(lat1: np.ndarray, lon1: np.ndarray, lat2: np.ndarray,
             lon2: np.ndarray) -> np.ndarray:
    """Geodesic distance (m) on WGS 84 between point pairs given in degrees (vectorized)."""
    shape = np.broadcast(np.asarray(lat1), np.asarray(lon1), np.asarray(lat2),
                         np.asarray(lon2)).shape
    lo1, la1, lo2, la2 = (np.broadcast_to(np.asarray(a, dtype=float), shape).ravel()
                          for a in (lon1, lat1, lon2, lat2))
    if lo1.size == 1:  # pyproj reads a one-element array as a scalar (NumPy warns)
        _, _, d = GEOD.inv(float(lo1[0]), float(la1[0]), float(lo2[0]), float(la2[0]))
    else:
        _, _, d = GEOD.inv(lo1, la1, lo2, la2)
    return np.asarray(d, dtype=float).reshape(shape)


def path_length(lat: np.ndarray, lon: np.ndarray,
                group: np.ndarray | None = None) -> np.ndarray | float:
    """Length (m) of the geodesic polyline through the points, in order.

    With ``group`` (one non-decreasing integer label per point, 0..n-1), the length of each
    group's polyline as an array; without it, one float.
    """
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    if group is None:
        return float(distance(lat[:-1], lon[:-1], lat[1:], lon[1:]).sum()) if lat.size > 1 \
            else 0.0
    group = np.asarray(group, dtype=np.int64)
    n = int(group.max()) + 1 if group.size else 0
    same = group[1:] == group[:-1]
    d = distance(lat[:-1][same], lon[:-1][same], lat[1:][same], lon[1:][same])
    return np.bincount(group[1:][same], weights=d, minlength=n)

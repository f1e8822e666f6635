"""Geomagnetic reference field from the World Magnetic Model (via ``pygeomag``).

The FM method needs :math:`m_g`, the geomagnetic field in NED at the vehicle's location
(Ko et al. 2019 eq. 23, §4 and Table 6).  ``pygeomag`` ships the WMM coefficient files
WMM2010, WMM2015, WMM2015v2, WMM2020 and WMM2025; by default the model is chosen by date.
"""
from __future__ import annotations

import datetime as _dt
import math

import numpy as np

__all__ = ["MODELS", "field", "field_nT", "decimal_year", "model_for_date"]

#: model name -> (coefficient file inside pygeomag, first valid year, end year)
MODELS = {
    "WMM2010": ("wmm/WMM_2010.COF", 2010.0, 2015.0),
    "WMM2015": ("wmm/WMM_2015.COF", 2015.0, 2020.0),
    "WMM2015v2": ("wmm/WMM_2015v2.COF", 2015.0, 2020.0),
    "WMM2020": ("wmm/WMM_2020.COF", 2020.0, 2025.0),
    "WMM2025": ("wmm/WMM_2025.COF", 2025.0, 2030.0),
}
#: model chosen for a date when none is named (the latest release of each epoch)
_DEFAULT_BY_EPOCH = ["WMM2010", "WMM2015v2", "WMM2020", "WMM2025"]
_cache: dict = {}


def decimal_year(date) -> float:
    """Decimal year of a ``datetime.date``/``datetime``, an ISO string 'YYYY-MM-DD' or a number."""
    if isinstance(date, (int, float)) and not isinstance(date, bool):
        y = float(date)
        if not math.isfinite(y):
            raise ValueError(f"date must be finite, got {date!r}")
        return y
    if isinstance(date, str):
        try:
            date = _dt.date.fromisoformat(date.strip())
        except ValueError:
            raise ValueError(f"date must be ISO 'YYYY-MM-DD', got {date!r}") from None
    if isinstance(date, _dt.datetime):
        date = date.date()
    if not isinstance(date, _dt.date):
        raise ValueError(f"date must be a date, an ISO string or a decimal year, got {date!r}")
    start = _dt.date(date.year, 1, 1)
    days = (_dt.date(date.year + 1, 1, 1) - start).days
    return date.year + (date - start).days / days


def model_for_date(year: float) -> str:
    """The default WMM release valid at decimal year ``year``."""
    for name in _DEFAULT_BY_EPOCH:
        _, lo, hi = MODELS[name]
        if lo <= year < hi:
            return name
    lo = MODELS[_DEFAULT_BY_EPOCH[0]][1]
    hi = MODELS[_DEFAULT_BY_EPOCH[-1]][2]
    raise ValueError(f"date {year:.3f} is outside every shipped World Magnetic Model "
                     f"(valid {lo:.0f}.0 to {hi:.0f}.0)")


def _geomag(model: str):
    from pygeomag import GeoMag
    if model not in _cache:
        _cache[model] = GeoMag(coefficients_file=MODELS[model][0])
    return _cache[model]


def field_nT(lat: float, lon: float, alt: float = 0.0, date=None, model: str | None = None) -> dict:
    """Geomagnetic field at a place and date, in nT.

    Parameters
    ----------
    lat, lon : float
        Geodetic latitude [-90, 90] and longitude [-180, 180], degrees.
    alt : float
        Height above the WGS-84 ellipsoid, metres (-1 km to 850 km).
    date : date, str, float or None
        Date (default today).
    model : str, optional
        One of :data:`MODELS`; default chosen by date.

    Returns
    -------
    dict with ``north_nT``, ``east_nT``, ``down_nT``, ``model`` (and ``decimal_year``).
    """
    vals = {}
    for name, v in (("lat", lat), ("lon", lon), ("alt", alt)):
        try:
            vals[name] = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number, got {v!r}") from None
        if not math.isfinite(vals[name]):
            raise ValueError(f"{name} must be finite, got {v!r}")
    if not -90.0 <= vals["lat"] <= 90.0:
        raise ValueError(f"lat must be within [-90, 90] degrees, got {lat}")
    if not -180.0 <= vals["lon"] <= 180.0:
        raise ValueError(f"lon must be within [-180, 180] degrees, got {lon}")
    if not -1000.0 <= vals["alt"] <= 850e3:
        raise ValueError(f"alt must be within [-1000, 850000] m, got {alt}")
    year = decimal_year(_dt.date.today() if date is None else date)
    if model is None:
        model = model_for_date(year)
    elif model not in MODELS:
        raise ValueError(f"unknown model {model!r}; choose one of {', '.join(MODELS)}")
    _, lo, hi = MODELS[model]
    if not lo <= year < hi:
        raise ValueError(f"date {year:.3f} is outside {model}'s validity ({lo:.1f} to {hi:.1f})")
    r = _geomag(model).calculate(glat=vals["lat"], glon=vals["lon"], alt=vals["alt"] / 1000.0, time=year)
    return {"north_nT": float(r.x), "east_nT": float(r.y), "down_nT": float(r.z), "model": model,
            "decimal_year": year}


def field(lat: float, lon: float, alt: float = 0.0, date=None, model: str | None = None) -> np.ndarray:
    """Geomagnetic field :math:`m_g` in NED, µT (the unit the estimators take)."""
    r = field_nT(lat, lon, alt, date, model)
    return np.array([r["north_nT"], r["east_nT"], r["down_nT"]]) / 1000.0

"""Moments of inertia at each sample, from the aircraft config and the fuel on board.

`inertia_at(aircraft, columns)` gives (ixx, iyy, izz, ixz) arrays in slug ft^2 (body axes):
the config's `inertia_slug_ft2` plus, when the aircraft names a `fuel_inertia` model, the fuel's
contribution at each sample's fuel state. The fuel state comes from the `fuel_left_lb` /
`fuel_right_lb` channels when a recording has them (an import of tank quantities), else from
`fuel_lb` split evenly between the tanks (X-Plane and the stand-in send the total only).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import NamedTuple

import numpy as np

from ftplan.core.errors import FtplanError
from ftplan.settings import Aircraft


class InertiaError(FtplanError):
    """The aircraft's inertia model is unknown or its fuel channels are missing."""


class InertiaSamples(NamedTuple):
    ixx: np.ndarray
    iyy: np.ndarray
    izz: np.ndarray
    ixz: np.ndarray


def t38a_fuel_inertia(wfl: np.ndarray, wfr: np.ndarray) -> InertiaSamples:
    """Fuel contribution to the T-38A inertias (slug ft^2) for left/right fuel WFL, WFR (lb).

    Shepherd, Jorris & Gray, "Limited aerodynamic system identification of the T-38A using
    SIDPAC", IEEE Aerospace Conf. 2010 (facts.md section 5): the zero-fuel inertias (1553.6,
    28333.72, 29266, 47.25) belong in the aircraft config, these terms are added to them;
    Iyy takes the x and z terms of both tanks.
    """
    wfl = np.asarray(wfl, float)
    wfr = np.asarray(wfr, float)
    ixx_l = 2.43186279e-8 * (55.74415428 + wfl) * (450464.1502 - 1336.852141 * wfl + wfl**2)
    ixx_r = np.where(
        wfr <= 1000.0,
        1.429572953e-8 * (wfr - 1479.23189) * (wfr - 1108.152712) * (wfr - 2.971601441),
        5.738417234e-14
        * (2722.258505 - wfr)
        * (wfr - 1350.000002)
        * (wfr - 1349.999998)
        * (1.307231912e6 - 2246.212161 * wfr + wfr**2),
    )
    izz_l = (
        1.319074486e-10
        * (0.005072772213 + wfl)
        * (337.372297 + wfl)
        * (7.20647684e6 - 5137.151321 * wfl + wfl**2)
    )
    izz_r = (
        1.090972066e-10
        * (2827.719311 - wfr)
        * (0.005072711818 + wfr)
        * (3.315606698e6 - 2680.168835 * wfr + wfr**2)
    )
    ixz_l = 4.43948009e-8 * (wfl - 4021.220951) * (wfl - 732.6733307) * (wfl - 10.50598976)
    ixz_r = (
        3.149396586e-11
        * (wfr - 1348.969404)
        * (0.005072705039 + wfr)
        * (-3.644552245e6 + 2929.66091 * wfr - wfr**2)
    )
    iyy = ixx_l + izz_l + ixx_r + izz_r
    return InertiaSamples(ixx_l + ixx_r, iyy, izz_l + izz_r, ixz_l + ixz_r)


FUEL_INERTIA_MODELS: dict[str, Callable[[np.ndarray, np.ndarray], InertiaSamples]] = {
    "t38a-sidpac-2010": t38a_fuel_inertia,
}


def fuel_tanks(columns: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) fuel in lb per sample: the tank channels, or fuel_lb split evenly."""
    if "fuel_left_lb" in columns and "fuel_right_lb" in columns:
        left = np.asarray(columns["fuel_left_lb"], float)
        right = np.asarray(columns["fuel_right_lb"], float)
        if np.all(np.isfinite(left)) and np.all(np.isfinite(right)):
            return left, right
    if "fuel_lb" not in columns:
        raise InertiaError("telemetry has no fuel_lb channel, needed for the fuel-dependent Iyy")
    half = 0.5 * np.asarray(columns["fuel_lb"], float)
    return half, half


def inertia_at(aircraft: Aircraft, columns: Mapping[str, np.ndarray], n: int) -> InertiaSamples:
    """(ixx, iyy, izz, ixz), each of length n, at every sample of the recording."""
    base = aircraft.inertia_slug_ft2
    const = InertiaSamples(*(np.full(n, float(getattr(base, k))) for k in InertiaSamples._fields))
    if not aircraft.fuel_inertia:
        return const
    model = FUEL_INERTIA_MODELS.get(aircraft.fuel_inertia)
    if model is None:
        raise InertiaError(
            f"aircraft {aircraft.name}: fuel_inertia: unknown model {aircraft.fuel_inertia!r} "
            f"(known: {', '.join(FUEL_INERTIA_MODELS)})"
        )
    extra = model(*fuel_tanks(columns))
    return InertiaSamples(*(c + e for c, e in zip(const, extra, strict=True)))

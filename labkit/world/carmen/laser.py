"""The front laser's rules: PARAM lines, field of view, maximum range and "no return".

:class:`_Params` holds the log's ``PARAM`` lines. :func:`_geometry` turns keywords, ``PARAM``
lines or the beam count into the fan of beams (``_fan_*``). :func:`_range_max` decides the
scanner's maximum range (keyword, ``PARAM``, SICK error codes in the data, plateaus) and
:func:`_no_return` replaces the readings that mean "nothing detected" by ``+inf``. The rules are
those listed in the Notes of :func:`~labkit.world.carmen.read_carmen`.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from labkit.world.carmen.errors import _STACKLEVEL, CarmenFormatError, CarmenWarning

__all__ = ["FLASER_FOV"]

#: Field of view assumed for ``FLASER`` scans without ``PARAM`` lines, radians (a SICK LMS
#: scanning 180 degrees).
FLASER_FOV: float = math.pi

# PARAM names describing the front laser, in order of preference. CARMEN's laser module
# (``[laser]`` in carmen.ini, logged as ``laser_<name>``) takes fov and resolution in degrees
# (its driver refuses radians); newer CARMEN names the lasers ``laserN`` and the robot says
# which is in front with ``robot_frontlaser_id``. ``robot_front_laser_max`` (metres) is the one
# maximum-range name other CARMEN readers (MRPT, GMapping) use; the others are accepted too.
_FOV_PARAMS = (
    "laser_front_laser_fov",
    "laser_frontlaser_fov",
    "robot_front_laser_fov",
    "robot_frontlaser_fov",
)
_RES_PARAMS = (
    "laser_front_laser_resolution",
    "laser_frontlaser_resolution",
    "robot_front_laser_resolution",
    "robot_frontlaser_resolution",
)
_MAX_PARAMS = (
    "robot_front_laser_max",
    "robot_frontlaser_max",
    "laser_front_laser_max_range",
    "laser_front_laser_maxrange",
    "laser_frontlaser_maxrange",
    "simulator_frontlaser_maxrange",
)
_FOV_DEG_LIMITS = (6.3, 360.0)  # a "fov" of 2*pi or less is radians, which CARMEN refuses
_RES_DEG_LIMITS = (0.05, 45.0)  # radians of 0.25..1 degree are 0.004..0.017

# Scanning modes of a SICK LMS 2xx, degrees: field of view and angular resolution. CARMEN's
# driver gives a full fan fov/res + 1 beams from -fov/2 to +fov/2 (181, 361, 101, 201, 401);
# older drivers and corrected logs such as the Intel log drop the last beam (180, 360 ...).
_SICK_FOV_DEG = (180.0, 100.0)
_SICK_RES_DEG = (1.0, 0.5, 0.25)

# SICK LMS 2xx error codes are the top values of the range word: 8183..8191 (13 bits, cm in the
# 80 m mode, "measured value > maximum" to "measurement invalid") and 32759..32767 (15 bits, mm
# in the 32 m mode). Each band: (lowest code, highest code, nominal range of the mode, name).
_SICK_BANDS = (
    (81.83, 81.91, 80.0, "SICK LMS 80 m mode (cm) codes 81.83-81.91 m"),
    (32.759, 32.767, 32.0, "SICK LMS 32 m mode (mm) codes 32.759-32.767 m"),
)
_PLATEAU_50 = 50.0  # the maximum CARMEN writes for a SICK PLS (and some simulators)
_LMS_MAX = (80.0, 81.91)  # a largest reading in here is an LMS's maximum (80 m mode)
_DEFAULT_RANGE_MAX = 80.0
_EPS = 1e-9
_MAX_CODES = 50  # at most this many distinct no-return code values kept in metadata


def _close(a: float, b: float, rel: float = 1e-6) -> bool:
    return abs(a - b) <= rel * max(abs(a), abs(b))


# ---------------------------------------------------------------------------- PARAM lines


class _Params:
    """The log's ``PARAM`` lines: value strings and line numbers, the last one winning."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.values: dict[str, str] = {}
        self.lines: dict[str, int] = {}

    def add(self, name: str, value: str, lineno: int) -> None:
        self.values[name] = value
        self.lines[name] = lineno

    def first(
        self, names: tuple[str, ...], what: str, limits: tuple[float, float] | None = None
    ) -> tuple[str, float, int] | None:
        """The first of ``names`` present, as (name, value, line); checks it is a number."""
        for name in names:
            if name not in self.values:
                continue
            raw, lineno = self.values[name], self.lines[name]
            try:
                value = float(raw)
            except ValueError:
                value = math.nan
            ok = math.isfinite(value) and (limits is None or limits[0] <= value <= limits[1] + _EPS)
            if not ok:
                want = f"{what} between {limits[0]:g} and {limits[1]:g}" if limits else what
                hint = (
                    " (CARMEN writes laser angles in degrees; a value this small looks like "
                    "radians); pass fov= / angle_increment= (radians) to override"
                    if limits
                    else ""
                )
                raise CarmenFormatError(
                    f"{self.path}:{lineno}: PARAM {name}: expected {want}, found {raw!r}{hint}"
                )
            return name, value, lineno
        return None

    def laser_names(self, suffix: str, classic: tuple[str, ...]) -> tuple[str, ...]:
        """``classic`` names, after ``laser_laserN_<suffix>`` when ``robot_frontlaser_id`` = N."""
        lid = self.values.get("robot_frontlaser_id", "").strip()
        return (f"laser_laser{lid}_{suffix}", *classic) if lid.isdigit() else classic


# ---------------------------------------------------------------------------- geometry


def _fan_from_fov(n: int, fov: float) -> tuple[float, float, str]:
    """angle_min, angle_increment and layout for a field of view alone (radians)."""
    if any(_close(fov / n, math.radians(r), 1e-9) for r in _SICK_RES_DEG):
        return -fov / 2, fov / n, "n = fov/resolution beams from -fov/2, last end omitted"
    if n == 1:
        return 0.0, fov, "a single beam straight ahead"
    return -fov / 2, fov / (n - 1), "both ends, fov/(n-1) apart"


def _fan_from_increment(n: int, inc: float) -> tuple[float, float, str]:
    """angle_min, angle_increment and layout for an angular resolution alone (radians)."""
    sick = [math.radians(f) for f in _SICK_FOV_DEG]
    if not any(_close((n - 1) * inc, f) for f in sick) and any(_close(n * inc, f) for f in sick):
        return -n * inc / 2, inc, "n = fov/resolution beams from -fov/2, last end omitted"
    return -(n - 1) * inc / 2, inc, "centred, both ends"


def _fan_from_both(n: int, fov: float, inc: float) -> tuple[float, float, str] | None:
    """angle_min, angle_increment and layout for both, or None if they disagree with n."""
    if n > 1 and _close((n - 1) * inc, fov):
        return -fov / 2, inc, "both ends"
    if _close(n * inc, fov):
        return -fov / 2, inc, "n = fov/resolution beams from -fov/2, last end omitted"
    return None


def _fan_from_keywords(
    n: int, fov: float | None, angle_increment: float | None, path: Path
) -> tuple[float, float, float, str]:
    """Rule 1 of :func:`_geometry`: the ``fov`` and/or ``angle_increment`` keywords."""
    if fov is not None and angle_increment is not None:
        fan = _fan_from_both(n, fov, angle_increment)
        if fan is None:
            raise ValueError(
                f"read_carmen: fov={fov!r} and angle_increment={angle_increment!r} disagree "
                f"with the n = {n} beams of {path}: expected (n - 1) * angle_increment == fov "
                f"(both ends) or n * angle_increment == fov (last end omitted), found "
                f"{(n - 1) * angle_increment!r} and {n * angle_increment!r}"
            )
        source = "keyword fov and angle_increment"
    elif fov is not None:
        fan, source = _fan_from_fov(n, fov), "keyword fov"
    else:
        assert angle_increment is not None
        fan, source = _fan_from_increment(n, angle_increment), "keyword angle_increment"
    lo, inc, layout = fan
    return lo, inc, -2.0 * lo if n > 1 else inc, f"{source}: {layout}"


def _fan_from_params(
    n: int, params: _Params, path: Path, las_n_line: int
) -> tuple[float, float, str] | None:
    """Rule 2 of :func:`_geometry`: angle_min, angle_increment, source, or None without PARAMs."""
    p_fov = params.first(params.laser_names("fov", _FOV_PARAMS), "degrees", _FOV_DEG_LIMITS)
    p_res = params.first(params.laser_names("resolution", _RES_PARAMS), "degrees", _RES_DEG_LIMITS)
    if p_fov and p_res:
        fan = _fan_from_both(n, math.radians(p_fov[1]), math.radians(p_res[1]))
        if fan is None:
            raise CarmenFormatError(
                f"{path}:{p_fov[2]}: PARAM {p_fov[0]}: expected a field of view of (n - 1) or n "
                f"times the resolution {p_res[1]:g} deg (PARAM {p_res[0]}, line {p_res[2]}) for "
                f"the n = {n} beams of FLASER (line {las_n_line}), found {p_fov[1]:g} deg "
                f"({p_fov[1] / p_res[1]:g} steps); pass fov= and angle_increment= to override"
            )
        source = f"PARAM {p_fov[0]} and {p_res[0]}"
    elif p_fov:
        fan, source = _fan_from_fov(n, math.radians(p_fov[1])), f"PARAM {p_fov[0]}"
    elif p_res:
        fan, source = _fan_from_increment(n, math.radians(p_res[1])), f"PARAM {p_res[0]}"
    else:
        return None
    lo, inc, layout = fan
    return lo, inc, f"{source}: {layout}"


def _geometry(
    n: int,
    params: _Params,
    fov: float | None,
    angle_increment: float | None,
    path: Path,
    las_n_line: int,
) -> tuple[float, float, float, str]:
    """angle_min, angle_increment, nominal fov (radians) and the rule used.

    Warns (for read_carmen's caller, ``stacklevel`` 3) when the field of view is assumed.
    """
    if fov is not None or angle_increment is not None:
        return _fan_from_keywords(n, fov, angle_increment, path)
    from_params = _fan_from_params(n, params, path, las_n_line)
    if from_params is not None:
        lo, inc, rule = from_params
        return lo, inc, -2.0 * lo if n > 1 else inc, rule
    if n in (180, 360):
        # Bit-identical to the reader's original rule for the Intel log's 180 beams.
        return (
            -FLASER_FOV / 2,
            FLASER_FOV / n,
            FLASER_FOV,
            (f"beam count {n}: pi/n from -pi/2, last end omitted"),
        )
    if n in (181, 361):
        return -math.pi / 2, math.pi / (n - 1), math.pi, f"beam count {n}: both ends"
    warnings.warn(
        f"{path}: FLASER has n = {n} beams, not a SICK LMS 180-degree count (180, 181, "
        f"360, 361), and no PARAM line gives the field of view: assumed 180 degrees, beams "
        f"pi/n apart from -pi/2; pass fov= or angle_increment= (radians) if that is wrong",
        CarmenWarning,
        stacklevel=_STACKLEVEL,
    )
    return (
        -FLASER_FOV / 2,
        FLASER_FOV / n,
        FLASER_FOV,
        (f"beam count {n}: unknown, assumed 180 deg, pi/n from -pi/2"),
    )


# ---------------------------------------------------------------------------- no return


def _keyword_range_max(
    range_max: float | None, max_range: float | None, range_min: float
) -> tuple[str, float] | None:
    """The ``range_max``/``max_range`` keyword given, as (name, value), or None."""
    given = [
        (k, v) for k, v in (("range_max", range_max), ("max_range", max_range)) if v is not None
    ]
    if len(given) == 2 and float(range_max) != float(max_range):  # type: ignore[arg-type]
        raise ValueError(
            f"read_carmen: range_max and max_range are synonyms, expected one of them or equal "
            f"values, found range_max={range_max!r} and max_range={max_range!r}"
        )
    if not given:
        return None
    key, value = given[0][0], float(given[0][1])  # type: ignore[arg-type]
    if not (math.isfinite(value) and value > range_min):
        raise ValueError(
            f"read_carmen: {key}: expected a finite range above range_min = {range_min!r} m, "
            f"found {value!r}"
        )
    return key, value


def _sick_band(finite: NDArray[np.float64]) -> tuple[float, float, float, str] | None:
    """The SICK code band at the top of the data: some readings in it, none above it."""
    if finite.size == 0:
        return None
    top = float(finite.max())
    for lo, hi, nominal, what in _SICK_BANDS:
        if lo - _EPS <= top <= hi + _EPS:
            return lo, hi, nominal, what
    return None


def _range_max(
    ranges: NDArray[np.float64],
    keyword: tuple[str, float] | None,
    params: _Params,
    range_min: float,
) -> tuple[float, str, tuple[float, float, float, str] | None]:
    """range_max, where it came from and the active SICK code band (or None)."""
    finite = ranges[np.isfinite(ranges)]
    band = _sick_band(finite)
    if keyword is not None:
        return keyword[1], f"keyword {keyword[0]}", band
    p_max = params.first(_MAX_PARAMS, "metres")
    if p_max is not None:
        if not p_max[1] > range_min:
            raise CarmenFormatError(
                f"{params.path}:{p_max[2]}: PARAM {p_max[0]}: expected a maximum range above "
                f"range_min = {range_min:g} m, found {params.values[p_max[0]]!r}"
            )
        return p_max[1], f"PARAM {p_max[0]}", band
    if band is not None:
        return band[2], f"{band[3]} at the top of the readings", band
    top = float(finite.max()) if finite.size else -math.inf
    if top == _PLATEAU_50:
        return _PLATEAU_50, "largest reading exactly 50.0 m (a SICK PLS's maximum)", None
    if _LMS_MAX[0] <= top <= _LMS_MAX[1]:
        return _LMS_MAX[0], f"largest reading {top:g} m in 80-81.91 m (SICK LMS maximum)", None
    return _DEFAULT_RANGE_MAX, "default 80.0 m (no keyword, PARAM or code in the data)", None


def _nonfinite_counts(ranges: NDArray[np.float64]) -> dict[str, int]:
    """How many ranges the file writes as ``inf``, ``-inf`` and ``nan``."""
    return {
        "inf": int(np.count_nonzero(ranges == np.inf)),
        "-inf": int(np.count_nonzero(ranges == -np.inf)),
        "nan": int(np.count_nonzero(np.isnan(ranges))),
    }


def _no_return(
    ranges: NDArray[np.float64],
    r_max: float,
    r_max_rule: str,
    band: tuple[float, float, float, str] | None,
    path: Path,
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """The ranges with no-return readings made ``+inf``, and ``metadata["no_return"]``.

    A no-return reading is a finite one at or above ``r_max``, or one in the SICK code
    ``band``. Warns (for read_carmen's caller, ``stacklevel`` 3) when the default maximum
    made readings no-return.
    """
    ranges = ranges.copy()
    with np.errstate(invalid="ignore"):
        code = np.isfinite(ranges) & (ranges >= r_max)
        if band is not None:
            code |= (ranges >= band[0] - _EPS) & (ranges <= band[1] + _EPS)
    codes, counts = np.unique(ranges[code], return_counts=True)
    n_code = int(np.count_nonzero(code))
    ranges[code] = np.inf
    rule = f"finite readings >= range_max {r_max:g} m"
    if band is not None:
        rule += f", and {band[3]} at the top of the readings,"
    rule += " -> +inf (REP 117 no return)"
    if n_code and r_max_rule.startswith("default"):
        warnings.warn(
            f"{path}: no keyword, PARAM line or known code gives the laser's maximum range: "
            f"assumed 80 m, which made {n_code} readings up to {float(codes.max()):g} m "
            f"no-return (+inf); pass range_max= if that is wrong",
            CarmenWarning,
            stacklevel=_STACKLEVEL,
        )
    meta = {
        "count": n_code,
        "codes": codes[:_MAX_CODES].tolist(),
        "counts": counts[:_MAX_CODES].tolist(),
        "rule": rule,
    }
    return ranges, meta

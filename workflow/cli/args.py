# SPDX-License-Identifier: GPL-2.0-or-later
"""Option parsing shared by the `wetshear` commands: lists of numbers, output times, pairs,
positive values, the shear-rate convention.  Every bad value is a UserError naming the option."""
from __future__ import annotations

import math

from continuum.profiles import PREFACTORS
from workflow.errors import UserError

#: the shear-rate conventions of (2.2) (continuum.profiles.PREFACTORS): `--convention paper|erf`
CONVENTIONS = tuple(PREFACTORS)


def add_convention(p, default: str, what: str = "") -> None:
    """The `--convention paper|erf` option of (2.2); argparse refuses any other value (exit 2)."""
    p.add_argument("--convention", choices=CONVENTIONS, default=default,
                   help=f"shear-rate prefactor of (2.2): paper (sqrt(2/pi)) or erf (1/sqrt(pi), the "
                        f"derivative of the erf profile){what} (default {default})")


def floats(text: str, name: str) -> list[float]:
    """Comma-separated finite numbers (at least one) of option ``name``."""
    try:
        vals = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        raise UserError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UserError(f"{name}: give at least one value")
    if not all(math.isfinite(v) for v in vals):
        raise UserError(f"{name}: values must be finite, got {text!r}")
    return vals


def pair(text: str | None, name: str, kind=float):
    """Two comma-separated finite values LO,HI of option ``name`` (None stays None)."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = tuple(kind(v) for v in parts)
    except ValueError:
        raise UserError(f"{name}: expected two comma-separated numbers, got '{text}'") from None
    if len(vals) != 2:
        raise UserError(f"{name}: expected two comma-separated values, got '{text}'")
    if not all(math.isfinite(v) for v in vals):
        raise UserError(f"{name} must be two finite numbers, got '{text}'")
    return vals


def check_finite(args, parser) -> None:
    """Every float option of the parsed ``args`` is finite (NaN, inf refused, naming the option)."""
    for action in parser._actions:
        v = getattr(args, action.dest, None)
        if isinstance(v, float) and not math.isfinite(v):
            name = action.option_strings[0] if action.option_strings else action.dest
            raise UserError(f"{name} must be finite, got {v}")


#: the output times a solver takes, non-dimensional (the paper runs to t* = 72; beyond T_MAX a
#: run is decades past the steady state, below T_MIN a time is round-off)
T_MIN, T_MAX = 1e-9, 1e5


def output_times(times: str | None, t_end: float) -> list[float]:
    """Output times from --times t1,t2,... (>= 0, strictly increasing) or 10 equal steps to --t-end,
    each 0 or in [T_MIN, T_MAX]."""
    if times is not None:
        out = floats(times, "--times")
    else:
        if not (math.isfinite(t_end) and T_MIN <= t_end <= T_MAX):
            raise UserError(f"--t-end = {t_end:g} must lie in [{T_MIN:g}, {T_MAX:g}] (non-dimensional time)")
        out = [t_end * k / 10 for k in range(1, 11)]
    if any(t < 0 for t in out):
        raise UserError(f"--times must be >= 0, got {out}")
    if any(t != 0 and not T_MIN <= t <= T_MAX for t in out):
        raise UserError(f"--times {out}: every time must be 0 or lie in [{T_MIN:g}, {T_MAX:g}] (non-dimensional)")
    if any(b <= c for c, b in zip(out, out[1:])):
        raise UserError(f"--times must be strictly increasing, got {out}")
    return out


def require_positive(a, *names: str) -> None:
    """Each attribute ``names`` of the parsed arguments ``a`` is finite and > 0 (option --a-b for a_b)."""
    for name in names:
        v = getattr(a, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name.replace('_', '-')} must be positive, got {v}")


def output_file(path, name: str, suffixes: tuple[str, ...] = ()):
    """The Path of output option ``name``: not an existing directory (and, given ``suffixes``,
    named like one of them); checked before any work."""
    from pathlib import Path

    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{name} {p}: is a directory; give a file name")
    if suffixes and not p.name.endswith(suffixes):
        raise UserError(f"{name} {p}: expected a {' or '.join(suffixes)} file name")
    if p.parent.exists() and not p.parent.is_dir():
        raise UserError(f"{name} {p}: {p.parent} is not a directory")
    return p


def input_file(path, name: str):
    """The Path of input ``name``: an existing regular file."""
    from pathlib import Path

    p = Path(path)
    if p.is_dir():
        raise UserError(f"{name} {p}: is a directory, not a file")
    if not p.is_file():
        raise UserError(f"{name} {p}: no such file")
    return p


#: a shear-band width W in d_p: from a tenth of a particle to 100 particles (the paper's band is
#: 1.5 - 3.5 d_p wide); below, W^3 underflows (analytic drift: W = 1e-300 divided by zero)
BAND_WIDTH_RANGE = (0.1, 100.0)
#: the exponent alpha of W(z) = W_top [1 - (1 - z/H)^2]^alpha (2.1): > 0, or W grows downwards and
#: is infinite at the plate; the DEM fits give 0.3 - 1.1 (the paper 0.88, workflow.analysis.inputs
#: accepts a fit up to 1.5)
ALPHA_RANGE = (0.0, 10.0)
#: C_liq* search range of `calibrate --c-range`: the scan (241 log-spaced values) and the 320 scaled
#: times resolve at most 6 decades (0.025 decades per scan value); C* lies near 3 (paper: 3.099)
C_RANGE_LIMITS, C_RANGE_MAX_DECADES = (1e-4, 1e4), 6.0


def in_range(a, name: str, lo: float, hi: float, why: str, *, lo_open: bool = False) -> None:
    """Attribute ``name`` of the parsed ``a`` lies in [lo, hi] ((lo, hi] with lo_open); the message
    gives the range and ``why`` (what the bounds mean)."""
    v = getattr(a, name)
    ok = (lo < v if lo_open else lo <= v) and v <= hi
    if not ok:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        raise UserError(f"--{name.replace('_', '-')} = {v:g} is outside the valid range {rng}: {why}")


def finite_or_none(v) -> float | None:
    """A float for JSON output: NaN/inf -> None."""
    v = float(v)
    return v if math.isfinite(v) else None

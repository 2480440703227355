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
    """Two comma-separated values LO,HI of option ``name`` (None stays None)."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = tuple(kind(v) for v in parts)
    except ValueError:
        raise UserError(f"{name}: expected two comma-separated numbers, got '{text}'") from None
    if len(vals) != 2:
        raise UserError(f"{name}: expected two comma-separated values, got '{text}'")
    return vals


def output_times(times: str | None, t_end: float) -> list[float]:
    """Output times from --times t1,t2,... (>= 0, strictly increasing) or 10 equal steps to --t-end."""
    if times is not None:
        out = floats(times, "--times")
    else:
        if not (math.isfinite(t_end) and t_end > 0):
            raise UserError(f"--t-end must be positive, got {t_end}")
        out = [t_end * k / 10 for k in range(1, 11)]
    if any(t < 0 for t in out):
        raise UserError(f"--times must be >= 0, got {out}")
    if any(b <= c for c, b in zip(out, out[1:])):
        raise UserError(f"--times must be strictly increasing, got {out}")
    return out


def require_positive(a, *names: str) -> None:
    """Each attribute ``names`` of the parsed arguments ``a`` is finite and > 0 (option --a-b for a_b)."""
    for name in names:
        v = getattr(a, name)
        if not (math.isfinite(v) and v > 0):
            raise UserError(f"--{name.replace('_', '-')} must be positive, got {v}")


def finite_or_none(v) -> float | None:
    """A float for JSON output: NaN/inf -> None."""
    v = float(v)
    return v if math.isfinite(v) else None

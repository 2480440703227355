# SPDX-License-Identifier: GPL-2.0-or-later
"""Numbers as the report prints them: three significant digits and a unit, one helper for all.

``num(3.14159, "s")`` -> ``3.14 s``; ``num(1.234e-6, "m²")`` -> ``1.23 × 10<sup>-6</sup> m²``;
``pct(0.01234)`` -> ``1.23 %``; ``pm(1.063, 0.00042)`` -> ``1.06 ± 0.00042``.  The results are
HTML (escaped text, ``<sup>`` for powers of ten) for the page; ``text`` gives the plain form for
figure titles.  Exact counts below 10,000 (snapshots, cells, ranks) are printed as they are.
Missing or non-finite values print as ``n/a``.
"""
from __future__ import annotations

import html
import math
import re

SIG = 3
#: plain decimals from 0.001 up to (not including) 10,000; outside, a power of ten
_FIXED = (1e-3, 1e4)
NA = "n/a"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _parts(v: float, sig: int) -> tuple[str, int | None]:
    """(mantissa text, power of ten or None) of ``v`` rounded to ``sig`` significant digits."""
    r = float(f"{v:.{sig}g}")                       # round first: 9.996 -> 10.0 moves the exponent
    if r == 0:
        return "0", None
    e = math.floor(math.log10(abs(r)))
    if _FIXED[0] <= abs(r) < _FIXED[1]:
        decimals = sig - 1 - e
        return (f"{r:.{decimals}f}" if decimals > 0 else f"{r:.0f}"), None
    return f"{r / 10 ** e:.{sig - 1}f}", e


def num(v, unit: str = "", sig: int = SIG) -> str:
    """HTML of ``v`` with ``sig`` significant digits and ``unit`` (HTML, e.g. "m²", "d<sub>p</sub>")."""
    if v is None or not _is_number(v) or not math.isfinite(v):
        if isinstance(v, bool):
            return "yes" if v else "no"
        return NA if v is None or _is_number(v) else html.escape(str(v))
    if isinstance(v, int) and abs(v) < _FIXED[1]:
        s = str(v)
    else:
        m, e = _parts(float(v), sig)
        s = m if e is None else f"{m} × 10<sup>{e}</sup>"
    s = s.replace("-", "−")                           # a real minus sign
    return f"{s} {unit}" if unit else s


def text(v, unit: str = "", sig: int = SIG) -> str:
    """The plain-text form of ``num`` (figure titles, legends): ``1.23e-06 m²``."""
    if v is None or not _is_number(v) or not math.isfinite(v):
        return "yes" if v is True else "no" if v is False else NA
    if isinstance(v, int) and abs(v) < _FIXED[1]:
        s = str(v)
    else:
        m, e = _parts(float(v), sig)
        s = m if e is None else f"{m}e{e}"
    return f"{s} {unit}" if unit else s


def pct(v, sig: int = SIG, unit: str = "%") -> str:
    """A fraction as per cent: 0.01234 -> ``1.23 %`` (``unit=""``: ``1.23``, for a column whose
    header says "(%)")."""
    return num(None if v is None or not _is_number(v) else 100.0 * v, unit, sig)


def pm(v, err, unit: str = "", sig: int = SIG) -> str:
    """``value ± error unit``, both with ``sig`` significant digits."""
    if err is None or not _is_number(err) or not math.isfinite(err):
        return num(v, unit, sig)
    return f"{num(v, sig=sig)} ± {num(err, unit, sig)}"


_FLOAT = re.compile(r"(?<![\w.])-?\d+\.\d+(?:[eE][-+]?\d+)?|(?<![\w.])-?\d+[eE][-+]?\d+|(?<!\w)(?<!\w\.)\d{5,}(?![\w.])")


def _digits(token: str) -> int:
    mant = re.split(r"[eE]", token.lstrip("-"))[0].replace(".", "")
    return len(mant.lstrip("0")) or 1


def numbers_in(label: str, sig: int = SIG) -> str:
    """``label`` (text someone else wrote, e.g. a study tier "full-2D paper 25x8 dt=0.0120948")
    as HTML with each decimal number of more than ``sig`` digits rounded to ``sig`` (numbers
    already that short are kept as written: "kappa in [0.001, 0.005]")."""
    out, last = [], 0
    for m in _FLOAT.finditer(label):
        t = m.group()
        v = int(t) if t.isdigit() else float(t)           # a long count (steps) as x 10^n too
        out += [html.escape(label[last:m.start()]), num(v, sig=sig) if _digits(t) > sig else html.escape(t)]
        last = m.end()
    return "".join(out + [html.escape(label[last:])])


def numbers_in_text(label: str, sig: int = SIG) -> str:
    """The plain-text form of ``numbers_in`` (figure legends): "dt=0.0120948" -> "dt=0.0121"."""
    def sub(m):
        t = m.group()
        return text(int(t) if t.isdigit() else float(t), sig=sig) if _digits(t) > sig else t
    return _FLOAT.sub(sub, label)

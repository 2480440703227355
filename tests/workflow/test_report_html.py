# SPDX-License-Identifier: GPL-2.0-or-later
"""The report page as a reader gets it (workflow/report/html.py, numbers.py, lead.py).

``check_report_html(report_dir)`` parses a real index.html and checks that every image decodes
(embedded base64 or a file of the report folder), that no link or source points outside the
report folder (no '..', no absolute path, no URL scheme), and that no number in the visible text
has more than 4 significant digits (dates, clock times and hex digests exempt: they must be
exact).  test_pipeline.py calls it on the reports it builds (the synthetic chain and the real
tiny pipeline), so no extra run is made here; the tests below check the checker itself and the
number formatting.
"""
from __future__ import annotations

import base64
import io
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from workflow.report.numbers import num, numbers_in, pct, pm, text

MAX_DIGITS = 4
#: a number not glued to a word ("demo_ly4", "25x8" and "chunk.006" are names, "0..2927260" is not)
_NUMBER = re.compile(r"(?<!\w)(?<!\w\.)[-−]?(\d+(?:\.\d+)?|\.\d+)(?:[eE][-+−]?\d+)?(?!\w)")
#: what must be printed exactly: ISO dates and times, clock times, hex digests (commits, SHA-256)
#: and a time-step index ("step 95205": it names the dump file atoms.95205.txt)
EXEMPT = [re.compile(p) for p in (r"\d{4}-\d{2}-\d{2}(?:[T ]\d{2}:\d{2}(?::\d{2})?Z?)?", r"\b\d{1,2}:\d{2}(?::\d{2})?\b",
                                   r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,64}\b", r"\bstep \d+\b")]
_SKIP_TEXT = {"style", "script"}


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.texts: list[str] = []
        self.refs: list[tuple[str, str, str]] = []       # (tag, attribute, value)
        self._skip = 0

    def handle_starttag(self, tag, attrs):
        if tag in _SKIP_TEXT:
            self._skip += 1
        for k, v in attrs:
            if k in ("href", "src") and v is not None:
                self.refs.append((tag, k, v))

    def handle_endtag(self, tag):
        if tag in _SKIP_TEXT:
            self._skip -= 1

    def handle_data(self, data):
        if not self._skip and data.strip():
            self.texts.append(data)


def significant_digits(token: str) -> int:
    """Significant digits of a printed number: leading zeros never count, trailing zeros of a
    number without a decimal point neither (1230 has 3)."""
    mant = re.split(r"[eE]", token.lstrip("-−"))[0]
    if "." in mant:
        return len(mant.replace(".", "").lstrip("0")) or 1
    return len(mant.lstrip("0").rstrip("0")) or 1


def long_numbers(text_node: str) -> list[str]:
    """The numbers of ``text_node`` printed with more than MAX_DIGITS significant digits."""
    for pat in EXEMPT:
        text_node = pat.sub(" ", text_node)
    return [m.group() for m in _NUMBER.finditer(text_node) if significant_digits(m.group()) > MAX_DIGITS]


def _decodes(data: bytes, what: str) -> None:
    from PIL import Image
    with Image.open(io.BytesIO(data)) as im:
        im.verify()
    assert len(data) > 100, what


def check_report_html(rdir: Path) -> dict:
    """The checks of the module docstring on rdir/index.html; returns counts for the caller."""
    rdir = Path(rdir)
    page = _Page()
    page.feed((rdir / "index.html").read_text())
    images = 0
    for tag, attr, ref in page.refs:
        if ref.startswith("data:"):
            head, _, payload = ref.partition(",")
            assert head.startswith("data:image/") and head.endswith(";base64"), head
            _decodes(base64.b64decode(payload, validate=True), f"{tag} {attr} data:")
            images += 1
            continue
        assert not re.match(r"^[a-zA-Z][\w+.-]*:", ref), f"{tag} {attr}={ref!r}: a URL, not a file of the report"
        assert not ref.startswith(("/", "\\", "~")), f"{tag} {attr}={ref!r}: an absolute path"
        parts = Path(ref.split("#")[0]).parts
        assert ".." not in parts, f"{tag} {attr}={ref!r} leaves the report folder"
        target = rdir / ref.split("#")[0]
        assert target.is_file(), f"{tag} {attr}={ref!r}: no such file in {rdir}"
        if target.suffix.lower() in (".png", ".gif", ".jpg", ".jpeg"):
            _decodes(target.read_bytes(), ref)
            images += 1
    bad = [(t.strip()[:120], n) for t in page.texts for n in long_numbers(t)]
    assert not bad, f"{len(bad)} numbers with more than {MAX_DIGITS} significant digits, e.g. {bad[:5]}"
    assert images >= 5
    return {"images": images, "texts": len(page.texts), "refs": len(page.refs)}


# ---- the checker catches what it must ------------------------------------------------------
def _report(tmp_path: Path, body: str) -> Path:
    from PIL import Image
    buf = io.BytesIO()
    Image.new("RGB", (40, 30), (200, 10, 10)).save(buf, "PNG")
    (tmp_path / "a.png").write_bytes(buf.getvalue())
    b64 = base64.b64encode(buf.getvalue()).decode()
    imgs = "".join(f'<img src="data:image/png;base64,{b64}">' for _ in range(4)) + '<img src="a.png">'
    (tmp_path / "index.html").write_text(f"<html><body>{imgs}{body}</body></html>")
    return tmp_path


def test_checker_accepts_a_clean_page(tmp_path):
    body = ("<p>C* = 1.06 ± 4.17 × 10<sup>−4</sup>, 1230 steps, 5760 points, x = 0.00124, −3.10, 3.099, "
            "finished 2026-12-16T11:38:07Z at 11:38, commit 3fdeb39, sha 227d3ee941a7ab50; demo_ly4, 25x8, "
            "t = 6.0 s of shear (step 95205)</p>"
            '<a href="a.png">a.png</a><style>p{margin:1.23456px}</style>')
    assert check_report_html(_report(tmp_path, body))["images"] == 6


@pytest.mark.parametrize("body, words", [
    ("<p>C* = 1.06345</p>", "1.06345"),
    ("<p>102549 steps</p>", "102549"),
    ("<p>1.0634e-06 m^2</p>", "1.0634e-06"),
    ("<td>−0.0123456</td>", "0.0123456"),
    ("<p>steps 28840..2927260 in run.json</p>", "2927260"),
    ('<a href="../runs/x/metrics.json">m</a>', "leaves the report folder"),
    ('<a href="/tmp/x.png">m</a>', "absolute path"),
    ('<img src="http://example.org/x.png">', "a URL"),
    ('<a href="missing.json">m</a>', "no such file"),
    ('<img src="data:image/png;base64,aGVsbG8=">', "cannot identify"),
])
def test_checker_refuses(tmp_path, body, words):
    with pytest.raises(Exception, match=re.escape(words)):
        check_report_html(_report(tmp_path, body))


def test_significant_digits():
    assert [significant_digits(t) for t in ("1.06", "0.000417", "1230", "1234", "12300", "10.0", "7", "0.0")] \
        == [3, 3, 3, 4, 3, 3, 1, 1]


# ---- the one number format ---------------------------------------------------------------------
@pytest.mark.parametrize("v, unit, want", [
    (3.14159, "s", "3.14 s"), (1.234e-6, "m²", "1.23 × 10<sup>−6</sup> m²"), (9.996, "", "10.0"),
    (1234.5, "s", "1230 s"), (12345.6, "", "1.23 × 10<sup>4</sup>"), (102549, "", "1.03 × 10<sup>5</sup>"),
    (400, "", "400"), (0.001, "", "0.00100"), (0.0, "", "0"), (-0.00042, "", "−4.20 × 10<sup>−4</sup>"),
    (float("nan"), "s", "n/a"), (None, "s", "n/a"), (float("inf"), "", "n/a"),
])
def test_num(v, unit, want):
    assert num(v, unit) == want


def test_pct_pm_text_and_labels():
    assert pct(0.001869) == "0.187 %" and pct(None) == "n/a" and pct(0.5, unit="") == "50.0"
    assert pm(1.063, 0.0004166) == "1.06 ± 4.17 × 10<sup>−4</sup>" and pm(2.0, None, "s") == "2.00 s"
    assert text(1.234e-6, "m²") == "1.23e-6 m²" and text(12.5) == "12.5"
    assert numbers_in("full-2D paper 25x8 dt=0.0120948") == "full-2D paper 25x8 dt=0.0121"
    assert numbers_in("kappa in [0.001, 0.005, 0.125]") == "kappa in [0.001, 0.005, 0.125]"
    assert numbers_in("<b>z=2.625</b>") == "&lt;b&gt;z=2.62&lt;/b&gt;"
    assert not long_numbers(numbers_in("kappa=1.2345e-05 and 3.14159"))
    assert numbers_in("steps 28840..2927260") == "steps 28840..2.93 × 10<sup>6</sup>"

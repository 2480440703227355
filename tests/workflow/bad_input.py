# SPDX-License-Identifier: GPL-2.0-or-later
"""Helpers of the table-driven bad-input tests (tests/workflow/test_*_bad_input.py).

Each case runs one `wetshear` command in this process (``main``, as `python -m workflow.cli`
does, without an interpreter start per case) and asserts the contract of docs/workflow.md
("Bad input"): exit code 2, exactly one line on stderr of the form `wetshear CMD: error: ...`
holding the expected words, no traceback, and no output file created or changed.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

from workflow.cli.main import main


def snapshot(*roots: Path) -> dict[str, tuple[int, str]]:
    """Every regular file under ``roots``: path -> (size, SHA-256)."""
    out = {}
    for root in roots:
        root = Path(root)
        files = [root] if root.is_file() else (sorted(root.rglob("*")) if root.exists() else [])
        for p in files:
            if p.is_file():
                out[str(p)] = (p.stat().st_size, hashlib.sha256(p.read_bytes()).hexdigest())
    return out


def refused(capsys, argv: list[str], words: list[str], *watch: Path) -> str:
    """Run ``wetshear argv``; assert exit 2, one error line with ``words``, no traceback, and the
    files under ``watch`` unchanged (none created, changed or removed).  Returns the line."""
    before = snapshot(*watch)
    capsys.readouterr()
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own errors (unknown option, invalid choice)
        rc = exc.code
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert rc == 2, (argv, rc, out[-500:], err[-2000:])
    assert len(lines) == 1, (argv, err)
    assert "Traceback" not in err
    # argparse reports unknown arguments from the top-level parser: `wetshear: error: ...`
    assert lines[0].startswith((f"wetshear {argv[0]}: error: ", "wetshear: error: ")), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert snapshot(*watch) == before, f"{argv}: an output file was created or changed"
    return lines[0]


def no_nan_tokens(text: str) -> None:
    """JSON text holds no NaN / Infinity tokens (json.dumps(allow_nan=False) everywhere)."""
    for token in ("NaN", "Infinity"):
        assert token not in text, text[:500]


def env_runs(monkeypatch, root: Path) -> Path:
    monkeypatch.setenv("WETSHEAR_RUNS", str(root))
    os.makedirs(root, exist_ok=True)
    return root

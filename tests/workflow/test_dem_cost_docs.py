# SPDX-License-Identifier: GPL-2.0-or-later
"""The projected wall time of the `paper` scene that docs/scenes.md quotes ("Cost of the paper's own
settings", between its `<!-- dem-cost-table -->` lines) is the shipped plugin benchmark,
validation/bench/plugin.json, rendered by workflow.analysis.dem_cost.cost_table for the paper
scene's particles, steps and bed as `wetshear dem run paper --check` estimates them
(workflow.dem.preflight.check on dem_inputs/scenes/paper.toml: no LIGGGHTS run).  A changed
record or scene cannot leave a stale table: regenerate the block with
`.venv/bin/python tests/workflow/test_dem_cost_docs.py` and paste it."""
import json
import re
from pathlib import Path

from workflow.analysis.dem_cost import cost_table

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "scenes.md"
BENCH = ROOT / "validation" / "bench" / "plugin.json"
SCENE = ROOT / "dem_inputs" / "scenes" / "paper.toml"
BLOCK = re.compile(r"<!-- dem-cost-table -->\n(.*?)\n<!-- /dem-cost-table -->", re.S)
REGENERATE = "regenerate with .venv/bin/python tests/workflow/test_dem_cost_docs.py"


def paper_size() -> tuple[float, int, float, float]:
    """Particles (free + glued), steps, and the bed's L x L_y (d_p) of the paper scene."""
    from workflow.dem.preflight import check
    from workflow.dem.scene import load_scene
    scene = load_scene(str(SCENE))
    est, _ = check(scene, 1)
    return est.particles, est.steps, scene.width_m / scene.diameter_m, scene.periodic_length_m / scene.diameter_m


def expected() -> str:
    atoms, steps, Lx, Ly = paper_size()
    return cost_table(json.loads(BENCH.read_text()), atoms, steps, Lx, Ly)


def section() -> str:
    text = DOC.read_text()
    start = text.index("## Cost of the paper's own settings")
    return text[start:text.index("\n## ", start + 1)]


def test_the_projection_is_the_shipped_bench():
    blocks = BLOCK.findall(section())
    assert len(blocks) == 1, f"docs/scenes.md: one dem-cost-table block, not {len(blocks)}"
    assert blocks[0].strip() == expected().strip(), f"docs/scenes.md: the projection is stale: {REGENERATE}"


def test_the_prose_states_the_projected_scene():
    """The atoms, steps, particle-steps and bed the section states are the scene's."""
    atoms, steps, Lx, Ly = paper_size()
    text = " ".join(section().split())
    work = f"{atoms * steps:.4g}".replace("e+", "e")
    for fact in (f"{atoms:,.0f} atoms", f"{steps:,} steps", f"{work} particle-steps", f"{Lx:g} x {Ly:g} d_p bed"):
        assert fact in text, f"docs/scenes.md: the paper scene is {fact!r} (workflow.dem.preflight.check)"


if __name__ == "__main__":
    print(f"<!-- dem-cost-table -->\n{expected()}\n<!-- /dem-cost-table -->")

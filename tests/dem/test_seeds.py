# SPDX-License-Identifier: GPL-2.0-or-later
"""Every seed has insertion random streams of its own (issue 19): the three LIGGGHTS seeds of a run
(workflow/dem/deck.py) differ from each other and from every other seed's, for every seed a
scene or --seed accepts; a larger seed is refused."""
import tomllib
from pathlib import Path

import pytest

from workflow.dem.deck import _prime_seed, model_values
from workflow.dem.scene import MAX_SEED, load_scene, scene_from_dict
from workflow.errors import UserError

ROOT = Path(__file__).resolve().parents[2]


#: seeds whose streams coincided before the fix (a prime gap above 97), and the range's ends
FORMER_COLLISIONS = (5168, 5835, 6366, 7555, 8895, 10078, 11167, 11320, 12809, 14077)


def test_no_two_seeds_share_a_stream():
    """The streams of one seed differ and lie below the next seed's (so no two seeds share one);
    every 25th seed, the seeds that collided before, and the range's ends."""
    sample = sorted(set(range(1, MAX_SEED, 25)) | set(FORMER_COLLISIONS) | {MAX_SEED - 1})
    for seed in sample:
        got = [_prime_seed(seed, k) for k in (1, 2, 3)]
        assert got[0] < got[1] < got[2] < _prime_seed(seed + 1, 1), (seed, got)


def test_the_seeds_of_a_deck_are_the_streams():
    s = load_scene("tiny")
    vals = model_values(s)
    assert (vals["seed2"], vals["seed3"]) == (_prime_seed(s.seed, 2), _prime_seed(s.seed, 3))


@pytest.mark.parametrize("seed", [0, -3, MAX_SEED + 1, 100001, 2.5, True])
def test_a_seed_outside_the_range_is_refused(seed):
    raw = tomllib.loads((ROOT / "dem_inputs" / "scenes" / "tiny.toml").read_text())
    raw["run"] = {**raw.get("run", {}), "seed": seed}
    with pytest.raises(UserError, match=r"run.seed = .* must be an integer in 1 \.\. 99999"):
        scene_from_dict(raw, "t", "t.toml")

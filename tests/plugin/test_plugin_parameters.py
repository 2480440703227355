# SPDX-License-Identifier: GPL-2.0-or-later
"""Missing or invalid liquid/migration parameters stop LIGGGHTS with a message naming them."""
from __future__ import annotations

import re

import pytest

import plugin_harness as H

pytestmark = pytest.mark.dem

GOOD = {
    "surfaceTension": "scalar 0.072",
    "contactAngle": "peratomtype 20",
    "maxBridgeVolume": "scalar 8e-11",
}


def script(props):
    fixes = "\n".join(f"fix p{k} all property/global {name} {val}" for k, (name, val) in enumerate(props.items()))
    return H.header() + H.materials() + fixes + """
pair_style gran model hooke/stiffness tangential history cohesion liquid/migration
fix k1 all property/global kn peratomtypepair 1 1000
fix k2 all property/global kt peratomtypepair 1 1000
fix k3 all property/global gamman peratomtypepair 1 1
fix k4 all property/global gammat peratomtypepair 1 1
pair_coeff * *
timestep 1e-6
create_atoms 1 single 0 0 0
set atom * diameter 0.002 density 2500
run 1
"""


CASES = [
    ({"surfaceTension": "scalar -0.1"}, "invalid surfaceTension = -0.1"),
    ({"contactAngle": "peratomtype 90"}, "invalid contactAngle = 90"),
    ({"contactAngle": "peratomtype -5"}, "invalid contactAngle = -5"),
    ({"maxBridgeVolume": "scalar 0"}, "invalid maxBridgeVolume = 0"),
    ({"minBridgeVolume": "scalar -1e-12"}, "invalid minBridgeVolume = -1e-12"),
    ({"minBridgeVolume": "scalar 1e-10"}, "invalid minBridgeVolume = 1e-10"),
    ({"distributionCoefficient": "scalar 1.5"}, "invalid distributionCoefficient = 1.5"),
    ({"distributionCoefficient": "scalar -0.1"}, "invalid distributionCoefficient = -0.1"),
    ({"surfaceTension": None}, "missing fix property/global surfaceTension"),
    ({"contactAngle": None}, "missing fix property/global contactAngle"),
    ({"maxBridgeVolume": None}, "missing fix property/global maxBridgeVolume"),
]


@pytest.mark.parametrize("change,message", CASES, ids=[c[1].split(" = ")[0] for c in CASES])
def test_bad_parameter_stops_with_its_name(tmp_path, change, message):
    props = dict(GOOD)
    for k, v in change.items():
        if v is None:
            props.pop(k)
        else:
            props[k] = v
    res = H.run(script(props), tmp_path)
    assert res.returncode != 0
    assert message in res.output, res.output[-2000:]


def test_good_parameters_run(tmp_path):
    props = dict(GOOD, minBridgeVolume="scalar 0", distributionCoefficient="scalar 0.5")
    res = H.run(script(props), tmp_path)
    assert res.returncode == 0, res.output[-2000:]


def test_user_film_fix_without_ghost_communication_is_refused(tmp_path):
    """Both copies of a pair must see the same films: the film fix must reach the ghosts."""
    fix = "fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes no no 0\n"
    text = script(GOOD).replace("pair_style gran", fix + "pair_style gran", 1)
    res = H.run(text, tmp_path)
    assert res.returncode != 0
    assert "fix liquidFilmVolume must communicate to ghosts" in res.output, res.output[-2000:]


def test_user_film_fix_with_ghost_communication_is_used(tmp_path):
    fix = "fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes yes no 3e-11\n"
    text = script(GOOD).replace("pair_style gran", fix + "pair_style gran", 1)
    text += "compute f all reduce sum f_liquidFilmVolume\nthermo_style custom step c_f\nrun 0\n"
    res = H.run(text, tmp_path)
    assert res.returncode == 0, res.output[-2000:]
    assert res.thermo()["f"][-1] == pytest.approx(3e-11, rel=1e-12)  # LIGGGHTS drops "c_"


def test_wall_type_beyond_the_per_type_parameters_is_refused(tmp_path):
    """contactAngle has one value per create_box type: a mesh wall of type 2 in a 1-type box
    must stop at init (LIGGGHTS' or the model's check), never index past the type tables."""
    stl = ("solid p\nfacet normal 0 0 1\nouter loop\nvertex -0.005 -0.005 0\nvertex 0.005 -0.005 0\n"
           "vertex 0.005 0.005 0\nendloop\nendfacet\nendsolid p\n")
    wall = ("fix plane all mesh/surface file plane.stl type 2\n"
            "fix wall all wall/gran model hooke/stiffness tangential history cohesion liquid/migration "
            "mesh n_meshes 1 meshes plane\n")
    text = script(GOOD).replace("timestep 1e-6", wall + "timestep 1e-6", 1)
    res = H.run(text, tmp_path, files={"plane.stl": stl})
    assert res.returncode != 0
    assert "ERROR" in res.output and "atom type" in res.output, res.output[-2000:]
    assert "Loop time" not in res.output, res.output[-2000:]


# The on/off flags are keywords after the model names (CohesionModel::registerSettings),
# parsed by LIGGGHTS' Settings: its messages name the keyword and the value.
KEYWORD_CASES = [
    ("cohesion liquid/migration stopOnLostLiquid 2",
     "while parsing 'stopOnLostLiquid' argument: unknown option or wrong keyword order: '2'"),
    ("cohesion liquid/migration trimDryPairs 0",
     "while parsing 'trimDryPairs' argument: unknown option or wrong keyword order: '0'"),
    ("cohesion liquid/migration stopOnLost on", "Unknown argument or wrong keyword order: 'stopOnLost'"),
]


@pytest.mark.parametrize("words,message", KEYWORD_CASES, ids=["stop-value", "trim-value", "misspelt"])
def test_bad_keyword_stops_with_its_name(tmp_path, words, message):
    res = H.run(script(GOOD).replace("cohesion liquid/migration", words, 1), tmp_path)
    assert res.returncode != 0
    assert message in res.output, res.output[-2000:]
    assert "Loop time" not in res.output


#: the same settings in the two orders of the keywords
ORDERS = {"trim_on": ("stopOnLostLiquid off trimDryPairs on", "trimDryPairs on stopOnLostLiquid off"),
          "trim_off": ("stopOnLostLiquid off trimDryPairs off", "trimDryPairs off stopOnLostLiquid off"),
          "stop_on": ("stopOnLostLiquid on trimDryPairs on", "trimDryPairs on stopOnLostLiquid on")}


def _with(text: str, words: str) -> str:
    return text.replace("cohesion liquid/migration", "cohesion liquid/migration " + words, 1)


def test_the_keywords_are_accepted_in_any_order(tmp_path):
    """The same settings in either order give the same run, and each setting takes effect in both:
    the stirred scene (thousands of bridges) writes byte-identical dumps and LIGGGHTS lists the
    same neighbours for either order, trimming on lists fewer than off; the pull that loses liquid
    (test_plugin_lost_liquid.py) stops in both orders with stopOnLostLiquid on, at the same step."""
    from test_plugin_lost_liquid import script as lost_script

    out = {}
    for setting in ("trim_on", "trim_off"):
        for k, words in enumerate(ORDERS[setting]):
            wd = tmp_path / f"{setting}_{k}"
            res = H.run(_with(H.stirred_script(2, 2e-11), words), wd)
            assert res.returncode == 0 and "Loop time" in res.output, res.output[-2000:]
            out[setting, k] = ((wd / "atoms.dump").read_bytes(), (wd / "pairs.dump").read_bytes(),
                               [int(v) for v in re.findall(r"Total # of neighbors = (\d+)", res.log)])
        assert out[setting, 0] == out[setting, 1], f"{setting}: the two keyword orders ran differently"
    assert out["trim_on", 0][:2] == out["trim_off", 0][:2]                # trimming changes no result ...
    assert sum(out["trim_on", 0][2]) < 0.9 * sum(out["trim_off", 0][2])   # ... only the pair list
    stopped = []
    for k, words in enumerate(ORDERS["stop_on"]):
        wd = tmp_path / f"stop_on_{k}"
        res = H.run(_with(lost_script(), words), wd)
        assert res.returncode != 0 and "lost bridge liquid" in res.output, res.output[-2000:]
        stopped.append((wd / "atoms.dump").read_bytes())
    assert stopped[0] == stopped[1] and stopped[0]


@pytest.mark.parametrize("flag", ["stopOnLostLiquid", "trimDryPairs"])
def test_a_flag_left_as_fix_property_global_is_refused(tmp_path, flag):
    """Before the keywords, the flags were fix property/global scalars: a deck that still sets
    one must not silently run with the default."""
    text = script(GOOD).replace("pair_style gran", f"fix old all property/global {flag} scalar 1\npair_style gran", 1)
    res = H.run(text, tmp_path)
    assert res.returncode != 0
    assert f"{flag} is a keyword of pair_style gran" in res.output, res.output[-2000:]
    assert "Loop time" not in res.output


WALL = ("fix wall all wall/gran model hooke/stiffness tangential history cohesion liquid/migration "
        "primitive type 1 zplane -0.005 {words}\n")


def test_a_wall_takes_stop_on_lost_but_has_no_pair_list_to_trim(tmp_path):
    def run(words, name):
        text = script(GOOD).replace("timestep 1e-6", WALL.format(words=words) + "timestep 1e-6", 1)
        return H.run(text.replace("neighbor 0.0002 bin", "neighbor 0.0006 bin"), tmp_path / name)

    res = run("stopOnLostLiquid on", "stop")
    assert res.returncode == 0 and "Loop time" in res.output, res.output[-2000:]
    res = run("trimDryPairs off", "trim")
    assert res.returncode != 0
    assert "Unknown argument or wrong keyword order: 'trimDryPairs'" in res.output, res.output[-2000:]

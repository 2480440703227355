# SPDX-License-Identifier: GPL-2.0-or-later
"""The runner stops a chunk whose total liquid drifts or whose liquid is lost (real LIGGGHTS).

The input below is a real one-particle LIGGGHTS run whose films are changed between two `run`
commands (as a faulty liquid model would); the runner must spot it in the thermo stream and
stop with a clear error naming the step and the drift.
"""
from __future__ import annotations

import pytest

from workflow import layout as rp
from workflow.dem.deck import Chunk
from coarse_grain.progress import Progress
from workflow.dem.runner import DemRunError, check_tools, mpirun_command, run_chunk
from workflow.dem.scene import load_scene

pytestmark = pytest.mark.dem

INPUT = """
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
processors * * 1
region box block 0 0.01 0 0.01 0 0.01 units box
create_box 1 box
create_atoms 1 single 0.005 0.005 0.005 units box
set type 1 diameter 0.002
set type 1 density 2000
fix m_kn all property/global kn peratomtypepair 1 120
fix m_kt all property/global kt peratomtypepair 1 34
fix m_gn all property/global gamman peratomtypepair 1 1000
fix m_gt all property/global gammat peratomtypepair 1 0
fix m_mu all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep 1e-5
fix liquidFilmVolume all property/atom liquidFilmVolume scalar yes no no 0.0
fix liquidBridgeShare all property/atom liquidBridgeShare scalar yes no no 0.0
fix liquidLost all property/atom liquidLost scalar yes no no 0.0
fix integr all nve/sphere
run 0
set group all property/atom liquidFilmVolume 1e-10
compute liq all reduce sum f_liquidFilmVolume f_liquidBridgeShare f_liquidLost
compute liqmin all reduce min f_liquidFilmVolume f_liquidBridgeShare
variable liquid equal c_liq[1]+c_liq[2]
thermo_style custom step atoms ke c_liq[1] c_liq[2] v_liquid c_liqmin[1] c_liqmin[2] c_liq[3]
thermo_modify norm no format float %.17g
thermo 10
run 50
set group all property/atom @CHANGE@
run 50
write_restart @RESTART@
"""


@pytest.mark.parametrize("change,words", [
    ("liquidFilmVolume 1.000001e-10", ["liquid not conserved at step 50", "relative drift 1e-06"]),
    ("liquidLost 1e-15", ["liquid not conserved at step 50", "lost 1e-15"]),
])
def test_runner_stops_on_liquid_drift_or_loss(tmp_path, change, words):
    scene = load_scene("tiny")  # liquid mode full: the monitor is on
    run = tmp_path / "runs" / "monitor"
    rp.logs_dir(run).mkdir(parents=True)
    inp = tmp_path / "in.liggghts"
    inp.write_text(INPUT.replace("@CHANGE@", change).replace("@RESTART@", str(tmp_path / "r")))
    mpirun, liggghts, _ = check_tools(scene)
    cmd = mpirun_command(mpirun, liggghts, None, 1, inp)
    state = {"liquid_reference": None, "film_volume_m3": 1e-10, "n_free": 1,
             "max_liquid_drift": 0.0, "chunk_wall_s": {}}
    chunk = Chunk(index=0, stage="shear", step0=0, step1=100, first_of_stage=True, last_of_stage=True)
    with pytest.raises(DemRunError) as err:
        run_chunk(scene, run, chunk, state, cmd, Progress(100, enabled=False))
    for w in words:
        assert w in str(err.value), str(err.value)
    assert state["liquid_reference"] == 1e-10


def test_unchanged_liquid_passes(tmp_path):
    scene = load_scene("tiny")
    run = tmp_path / "runs" / "monitor"
    rp.logs_dir(run).mkdir(parents=True)
    rp.restarts_dir(run).mkdir(parents=True)
    inp = tmp_path / "in.liggghts"
    inp.write_text(INPUT.replace("@CHANGE@", "liquidFilmVolume 1e-10")
                   .replace("@RESTART@", str(rp.chunk_restart(run, 0))))
    mpirun, liggghts, _ = check_tools(scene)
    state = {"liquid_reference": None, "film_volume_m3": 1e-10, "n_free": 1,
             "max_liquid_drift": 0.0, "chunk_wall_s": {}}
    chunk = Chunk(index=0, stage="shear", step0=0, step1=100, first_of_stage=True, last_of_stage=True)
    rows = run_chunk(scene, run, chunk, state, mpirun_command(mpirun, liggghts, None, 1, inp),
                     Progress(100, enabled=False))
    assert int(rows[-1][0]) == 100 and state["max_liquid_drift"] == 0.0

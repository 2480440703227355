# SPDX-License-Identifier: GPL-2.0-or-later
"""Run the real LIGGGHTS with the liquid/migration plugin and parse its output.

Used by the tests in tests/plugin only: write an input script, run
`mpirun -np N -x LD_PRELOAD=<plugin> liggghts -in in.lmp` under `timeout -s KILL`,
then read thermo columns from the log, `dump local` and `dump custom` files.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = Path(os.environ.get("WETSHEAR_PLUGIN", ROOT / "liggghts_plugin" / "build" / "libliquidmigration.so"))

# Material block shared by the tests (SI units).  Hertz with a soft Young's modulus keeps
# the time step large; the liquid parameters are like docs/model.md §1 (2 mm glass beads, water).
MATERIALS = """\
fix m1 all property/global youngsModulus peratomtype {E}
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 {e}
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
"""

LIQUID = """\
fix l1 all property/global surfaceTension scalar {gamma}
fix l2 all property/global contactAngle peratomtype {theta}
fix l3 all property/global maxBridgeVolume scalar {vmax}
"""


def materials(E=5e6, e=0.9):
    return MATERIALS.format(E=E, e=e)


def liquid(gamma=0.072, theta=20.0, vmax=8e-11, vmin=None, chi=None):
    """The model's fix property/global parameters (the required three, vmin and chi if given)."""
    s = LIQUID.format(gamma=gamma, theta=theta, vmax=vmax)
    if vmin is not None:
        s += f"fix l4 all property/global minBridgeVolume scalar {vmin}\n"
    if chi is not None:
        s += f"fix l5 all property/global distributionCoefficient scalar {chi}\n"
    return s


#: the model's on/off keywords (docs/plugin.md "Parameters") by their harness argument
ON_OFF = {"stop_on_lost": "stopOnLostLiquid", "trim": "trimDryPairs"}


def cohesion(**flags) -> str:
    """`cohesion liquid/migration` with the on/off keywords given (1/True: on, 0/False: off;
    None or absent: the plugin's default), for the end of a pair_style gran line."""
    unknown = set(flags) - set(ON_OFF)
    assert not unknown, f"no such keyword: {sorted(unknown)}"
    words = [f"{ON_OFF[k]} {'on' if v else 'off'}" for k, v in flags.items() if v is not None]
    return " ".join(["cohesion liquid/migration", *words])


def header(box=0.01, boundary="f f f", processors=None, skin=0.0002):
    """Common start of an input: granular atoms, SI units, a cubic box of half width `box`."""
    procs = f"processors {processors}\n" if processors else ""
    return f"""\
atom_style granular
atom_modify map array
boundary {boundary}
newton off
communicate single vel yes
units si
{procs}region domain block -{box} {box} -{box} {box} -{box} {box} units box
create_box 1 domain
neighbor {skin} bin
neigh_modify delay 0
"""



def liquid_dumps(cols: str) -> str:
    """Every 500 steps: pairs.dump (id_i id_j V_b of compute pair/gran/local) and atoms.dump
    (the atom columns ``cols``, the id as an integer, the rest to 17 digits); thermo every 1000."""
    fmt = " ".join(["%d"] + ["%.17g"] * (len(cols.split()) - 1))
    return f"""compute pl all pair/gran/local id history
dump dl all local 500 pairs.dump c_pl[1] c_pl[2] c_pl[4]
dump_modify dl format "%.17g %.17g %.17g"
dump da all custom 500 atoms.dump {cols}
dump_modify da format "{fmt}"
thermo 1000"""


def stirred_script(kicks: int, film: float, vmax: float = 4e-11, trim=None, extra_atom_cols: str = "") -> str:
    """343 wet 2 mm particles (phi ~ 0.3) in a fully periodic 16 mm box, kicked every 1000 steps
    with a deterministic, position-dependent velocity field (so the input is independent of the
    number of ranks): thousands of bridge formations and ruptures across periodic images and
    processor boundaries, a list build every few tens of steps.  Every 500 steps: pairs.dump
    (id_i id_j V_b of compute pair/gran/local) and atoms.dump (id film share lost formed
    ruptured, then `extra_atom_cols`)."""
    cols = "id f_liquidFilmVolume f_liquidBridgeShare f_liquidLost f_liquidBridgeEvents[1] f_liquidBridgeEvents[2]"
    cols = (cols + " " + extra_atom_cols).strip()
    return (header(box=0.008, boundary="p p p") + materials() + liquid(vmax=vmax) + f"""
pair_style gran model hertz tangential history {cohesion(trim=trim)}
pair_coeff * *
timestep 5e-6
lattice sc 0.00228
create_atoms 1 box
set atom * diameter 0.002 density 2500
fix integr all nve/sphere
run 0
set group all property/atom liquidFilmVolume {film}
variable L equal 0.016
{liquid_dumps(cols)}
""" + stir(kicks))

@dataclass
class Result:
    returncode: int
    output: str
    workdir: Path

    @property
    def log(self) -> str:
        p = self.workdir / "log.liggghts"
        return p.read_text() if p.exists() else ""

    def thermo(self) -> dict[str, np.ndarray]:
        """All thermo blocks of the log concatenated: column name -> values."""
        lines = self.log.splitlines()
        cols: list[str] | None = None
        data: dict[str, list[float]] = {}
        for line in lines:
            parts = line.split()
            if parts and parts[0] == "Step":
                cols = parts
                for c in cols:
                    data.setdefault(c, [])
                continue
            if cols is None:
                continue
            if len(parts) == len(cols):
                try:
                    vals = [float(v) for v in parts]
                except ValueError:
                    cols = None
                    continue
                for c, v in zip(cols, vals):
                    data[c].append(v)
            else:
                cols = None
        return {k: np.array(v) for k, v in data.items()}


#: a run killed after this many seconds has hung: a guard, not a speed test (4 ranks oversubscribed
#: on 2 busy cores took 22 s per 1000 steps of the stirred scene, 2026-12-22, and a 120 s limit
#: killed a healthy run)
HANG_S = 900.0


def run(script: str, workdir: Path, np_: int = 1, timeout: float = HANG_S, files: dict | None = None) -> Result:
    """Run `script` with the plugin on `np_` ranks in `workdir`; never raises on failure."""
    assert PLUGIN.exists(), f"{PLUGIN} missing: run `make plugin`"
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(script)
    for name, text in (files or {}).items():
        (workdir / name).write_text(text)
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}
    liggghts = shutil.which("liggghts") or "/usr/bin/liggghts"
    if np_ == 1:  # MPI singleton: same code path, no mpirun start-up/tear-down cost
        env["LD_PRELOAD"] = str(PLUGIN)
        cmd = ["timeout", "-s", "KILL", str(timeout), liggghts, "-in", "in.lmp", "-echo", "none"]
    else:
        cmd = ["timeout", "-s", "KILL", str(timeout), "mpirun", "-np", str(np_), "--oversubscribe",
               "-x", f"LD_PRELOAD={PLUGIN}", liggghts, "-in", "in.lmp", "-echo", "none"]
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, errors="replace", env=env)
    return Result(proc.returncode, proc.stdout + proc.stderr, workdir)


def _dump_blocks(path: Path, item: str):
    """Yield (timestep, the `ITEM: <item>` header line, the n row lines) of each dump snapshot."""
    lines = Path(path).read_text().splitlines()
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            while not lines[k].startswith(f"ITEM: {item}"):
                k += 1
            yield step, lines[k], lines[k + 1:k + 1 + n]
            k += 1 + n
        else:
            k += 1


def read_dump_local(path: Path) -> list[tuple[int, np.ndarray]]:
    """`dump local` file -> [(timestep, rows x columns array)]."""
    out = []
    for step, _, body in _dump_blocks(path, "ENTRIES"):
        rows = [list(map(float, line.split())) for line in body]
        out.append((step, np.array(rows).reshape(len(body), -1) if body else np.zeros((0, 0))))
    return out


def read_dump_custom(path: Path) -> list[tuple[int, list[str], np.ndarray]]:
    """`dump custom` file -> [(timestep, column names, rows sorted by the first column)]."""
    out = []
    for step, head, body in _dump_blocks(path, "ATOMS"):
        cols = head.split()[2:]
        rows = np.array([list(map(float, line.split())) for line in body]).reshape(len(body), len(cols))
        rows = rows[np.argsort(rows[:, 0])] if body else rows
        out.append((step, cols, rows))
    return out


def willett(s, vb, reff, gamma, theta_rad):
    """Willett et al. (2000) simplified capillary force magnitude (docs/model.md §3.2), N."""
    f0 = 2 * np.pi * reff * gamma * np.cos(theta_rad)
    sh = np.where(s > 0, s, 0.0) * np.sqrt(reff / vb)
    return f0 / (1 + 1.05 * sh + 2.5 * sh**2)


def rupture_distance(vb, theta_rad):
    """s_c = (1 + theta/2) V_b^(1/3) (docs/model.md §3.2), m."""
    return (1 + theta_rad / 2) * np.cbrt(vb)


def stir(kicks: int, steps: int = 1000) -> str:
    """``kicks`` rounds of a smooth, seeded velocity field (wavelength v_L, the box length) and
    ``steps`` steps each: a bed stirred so that bridges form and rupture everywhere."""
    return f"""variable k loop {kicks}
label kick
variable vx atom 0.5*sin(2*PI*(y+0.37*z)/v_L+v_k)
variable vy atom 0.5*sin(2*PI*(z+0.53*x)/v_L+1.7*v_k)
variable vz atom 0.5*sin(2*PI*(x+0.71*y)/v_L+2.3*v_k)
velocity all set v_vx v_vy v_vz
run {steps}
next k
jump SELF kick
"""


def approach_and_retreat(V: float, n_in: int, n_out: int) -> str:
    """Groups g1 and g2 moved towards each other at +-V along x for n_in steps, then apart for
    n_out steps (a bridge forms on contact and ruptures on the way out)."""
    return f"""fix mv1 g1 move linear {V} 0 0
fix mv2 g2 move linear -{V} 0 0
run {n_in}
unfix mv1
unfix mv2
fix mv1 g1 move linear -{V} 0 0
fix mv2 g2 move linear {V} 0 0
run {n_out}
"""

# SPDX-License-Identifier: GPL-2.0-or-later
"""The transport-law contract (continuum.laws.base), run on every registered law."""
from __future__ import annotations

import numpy as np
import pytest

from continuum import grid as fv
from continuum import laws
from continuum import profiles as pr
from continuum.solvers import solve_full, solve_simplified

NZ, NX, DZ, DX = 6, 30, 8.0 / 6, 15.0 / 30


def _gdot():
    x = fv.centres(NX, NX * DX)
    z = fv.centres(NZ, NZ * DZ)
    W = pr.band_width(z, 4.0, 8.0, 0.88, 1.5)
    return np.asarray(pr.shear_rate(x[None, :], W[:, None], 22.73, "paper"), float)


def _data(law, nz=NZ):
    data = {}
    if "n_rows" in law.needs:
        data["n_rows"] = np.linspace(0.6, 1.4, nz)
    if "nu_of_t" in law.needs:            # a rupture rate that falls to a third over the run
        data["nu_of_t"] = {"t": [0.0, 1.0, 4.0], "nu_rel": [1.0, 0.6, 0.33]}
    return data or None


def _params(law, C=0.7):
    shape = {s.name: 0.5 * (s.lo + min(s.hi, 2.0)) for s in law.specs() if s.name != "C_liq"}
    return law.with_C(law.params(**shape), C)


@pytest.mark.parametrize("name", list(laws.LAWS))
def test_operator_conserves_and_keeps_off_diagonals_non_negative(name):
    law = laws.get(name)
    g = _gdot()
    for M in (law.matrix_2d(_params(law), g, DZ, DX, _data(law)), law.matrix_1d(_params(law), g[2], DX, {"n": 1.2})):
        M = M.toarray()
        assert np.abs(M.sum(axis=0)).max() < 1e-12 * np.abs(M).max()          # column sums zero: conservative
        off = M - np.diag(np.diag(M))
        assert off.min() >= 0.0                                                # an M-matrix: positivity
        assert np.diag(M).max() <= 0.0


@pytest.mark.parametrize("name", list(laws.LAWS))
def test_solution_scales_with_C_as_declared(name):
    law = laws.get(name)
    if not law.scales_with_C:
        pytest.skip(f"{name} does not scale with C")
    g = _gdot()
    shape = law.shape(_params(law))
    kw = dict(nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0, law=name, law_params=shape, law_data=_data(law),
              rtol=1e-7)
    t = np.array([2.0, 6.0])
    a = solve_full(times=t, C_liq=0.3, **kw).Q
    tau = law.clock(law.with_C(law.params(**shape), 0.3), t, _data(law))   # C t unless the law ages
    b = solve_full(times=tau, C_liq=1.0, clock_times=True, **kw).Q     # the unit solution on the clock
    assert np.abs(a - b).max() < 1e-5


@pytest.mark.parametrize("name", list(laws.LAWS))
@pytest.mark.parametrize("scheme", ["fast", "paper"])
def test_mass_conserved_and_positive_under_both_schemes(name, scheme):
    law = laws.get(name)
    g = _gdot()
    res = solve_full(times=[0.5, 2.0], C_liq=0.5, nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0, law=name,
                     law_params=law.shape(_params(law)), law_data=_data(law), scheme=scheme, dt=5e-3)
    assert np.allclose(res.mass, NX * DX * NZ * DZ, rtol=1e-12)
    assert res.Q.min() >= -1e-12
    assert res.Q[-1].std() > 1e-3                    # it did move liquid


def test_paper_law_is_the_grid_operator_bit_for_bit():
    g = _gdot()
    law = laws.get("paper")
    M = law.matrix_2d(law.params(C_liq=0.37), g, DZ, DX)
    assert (M != fv.operator_2d(g, 0.37, DZ, DX)).nnz == 0


def test_zero_shape_parameters_give_the_paper_law():
    g = _gdot()
    kw = dict(times=[1.0, 4.0], C_liq=0.4, nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0)
    ref = solve_full(**kw).Q
    for name, shape in (("immobile", {"f_immobile": 0.0}), ("grain", {"r_grain": 0.0})):
        assert np.abs(solve_full(law=name, law_params=shape, **kw).Q - ref).max() < 1e-12


def test_immobile_fraction_is_a_floor_and_the_mobile_rest_follows_the_paper():
    g = _gdot()
    kw = dict(times=[5.0, 50.0], nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0)
    f = 0.4
    imm = solve_full(C_liq=0.5, law="immobile", law_params={"f_immobile": f}, **kw).Q
    mob = solve_full(C_liq=0.5, Q_init=np.full((NZ, NX), 1.0 - f), **kw).Q
    assert np.abs(imm - (f + mob)).max() < 1e-12
    assert imm.min() >= f - 1e-12


def test_grain_carried_liquid_keeps_the_band_wetter_towards_the_power_law():
    """Steady state of the 1D grain law: Q ~ gdot^(-1/(1+r)) (docs/model.md §7)."""
    x = fv.centres(200, 6.0)
    g = np.asarray(pr.shear_rate(x, 3.0, 22.73, "paper"), float)
    r = 2.0
    kw = dict(times=[1e4], gdot=g, C_liq=1.0, Q0=1.0, nx=200, Lx=6.0, rtol=1e-6)
    paper = solve_simplified(**kw).Q[-1]
    grain = solve_simplified(law="grain", law_params={"r_grain": r}, **kw).Q[-1]
    assert grain[0] > paper[0]                        # the band centre keeps more liquid
    want = g ** (-1.0 / (1.0 + r))
    want *= grain.sum() / want.sum()
    assert np.abs(grain / want - 1).max() < 0.02


def test_bad_law_and_parameters_are_refused_by_name():
    with pytest.raises(laws.LawError, match="unknown law 'nope'.*paper"):
        laws.get("nope")
    with pytest.raises(laws.LawError, match="f_immobile = 2.*outside"):
        laws.get("immobile").params(f_immobile=2.0)
    with pytest.raises(laws.LawError, match="no parameter kappa"):
        laws.parse_params(laws.get("grain"), ["kappa=1"])
    with pytest.raises(laws.LawError, match="NAME=VALUE"):
        laws.parse_params(laws.get("grain"), ["r_grain"])
    with pytest.raises(laws.LawError, match="needs n_rows"):
        laws.get("depth").matrix_2d(laws.get("depth").params(), _gdot(), DZ, DX, None)


def test_every_law_declares_its_parameters_once():
    for name, cls in laws.LAWS.items():
        specs = cls.specs()
        assert specs[0].name == "C_liq"
        for s in specs:
            assert s.lo <= s.default <= s.hi and s.unit and s.doc
        assert cls.section.startswith("docs/model.md")


def test_every_shape_parameter_has_a_scan_inside_its_range():
    for cls in laws.LAWS.values():
        for s in cls.specs()[1:]:
            assert len(s.scan) >= 3 and list(s.scan) == sorted(set(s.scan))
            assert s.lo <= s.scan[0] and s.scan[-1] <= s.hi


def test_aging_law_runs_the_paper_law_on_its_clock():
    """C(t) = C / (1 + t/t_age): Q(t) = Q_paper(C t_age ln(1 + t/t_age)) (docs/model.md §7)."""
    g = _gdot()
    kw = dict(nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0, rtol=1e-7)
    t = np.array([2.0, 10.0, 40.0])
    aged = solve_full(times=t, C_liq=0.5, law="aging", law_params={"t_age": 5.0}, **kw).Q
    tau = 0.5 * 5.0 * np.log1p(t / 5.0)
    ref = solve_full(times=tau, C_liq=1.0, **kw).Q
    assert np.abs(aged - ref).max() < 1e-6
    young = solve_full(times=t, C_liq=0.5, law="aging", law_params={"t_age": 1e6}, **kw).Q
    assert np.abs(young - solve_full(times=t, C_liq=0.5, **kw).Q).max() < 1e-4    # t_age -> inf: the paper's law


def test_rupture_law_runs_the_paper_law_on_the_measured_rate():
    """C(t) = C nu(t)/nu(0): a rate that halves at t = 5 halves the clock's speed after it."""
    g = _gdot()
    data = {"nu_of_t": {"t": [0.0, 5.0, 5.001, 100.0], "nu_rel": [1.0, 1.0, 0.5, 0.5]}}
    kw = dict(nx=NX, nz=NZ, Lx=NX * DX, H=NZ * DZ, gdot=g, Q0=1.0, rtol=1e-7)
    t = np.array([2.0, 10.0])
    q = solve_full(times=t, C_liq=0.4, law="rupture", law_data=data, **kw).Q
    from continuum.laws.rupture import clock_of

    tau = 0.4 * clock_of(t, data["nu_of_t"]["t"], data["nu_of_t"]["nu_rel"])
    assert tau[1] == pytest.approx(0.4 * (5.0 + 2.5), rel=1e-3)      # half speed after t = 5
    ref = solve_full(times=tau, C_liq=1.0, **kw).Q
    assert np.abs(q - ref).max() < 1e-6

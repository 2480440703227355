# SPDX-License-Identifier: GPL-2.0-or-later
"""Units of docs/model.md §2 and their round trips."""
import math

import numpy as np
import pytest

from continuum.profiles import reference_shear_rate
from workflow.analysis.units import Scales
from workflow.errors import UserError


def test_paper_scales():
    # docs/model.md §6: gdot_c^s = 0.360 1/s for V = 0.018 m/s, W_top = 8.9 mm; V* = 22.73 at d_p = 2.2 mm
    assert reference_shear_rate(0.018, 8.9e-3) == pytest.approx(0.360, abs=5e-4)
    s = Scales(d_p=2.2e-3, V=0.018, W_top=8.9e-3)
    assert s.V_nd == pytest.approx(22.73, abs=0.01)
    assert s.c_liq_m2 == pytest.approx(2.2e-3 ** 2)


def test_round_trips_and_attrs():
    s = Scales(d_p=1e-3, V=0.05, W_top=4e-3)
    x = np.linspace(0, 0.02, 7)
    assert np.allclose(s.length_to_si(s.length_to_nd(x)), x)
    assert s.time_to_si(s.time_to_nd(3.3)) == pytest.approx(3.3)
    assert s.c_liq_to_si(s.c_liq_to_nd(2e-6)) == pytest.approx(2e-6)
    # time scale is 1/gdot_c: a time of 1/gdot_c seconds is one unit
    assert s.time_to_nd(1 / s.shear_rate_1_s) == pytest.approx(1.0)
    # a velocity of V is V*
    assert s.velocity_to_nd(0.05) == pytest.approx(s.V_nd)
    assert Scales.from_attrs(s.as_attrs()) == s
    assert all(math.isfinite(v) for v in s.as_attrs().values() if isinstance(v, float))


@pytest.mark.parametrize("bad", [dict(d_p=0, V=1, W_top=1), dict(d_p=1, V=-1, W_top=1),
                                 dict(d_p=1, V=1, W_top=float("nan"))])
def test_bad_scales(bad):
    with pytest.raises(UserError, match="unit scales"):
        Scales(**bad)

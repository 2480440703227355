# SPDX-License-Identifier: GPL-2.0-or-later
"""A film volume a hair below zero (round-off of the plugin's bookkeeping) is not bad input;
a truly negative or NaN one still is (coarse_grain.checks)."""
import numpy as np
import pytest

from coarse_grain.checks import check_atom_values
from coarse_grain.dump_reader import DumpFormatError, Snapshot

BOX = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])


def _snap(film):
    film = np.asarray(film, float)
    data = np.column_stack([np.arange(1, film.size + 1), film])
    return Snapshot("atoms.1.txt", 1, BOX, (False, True, False), ["id", "f_liquidFilmVolume"], data, "atoms", 1)


def test_roundoff_below_zero_passes():
    # measured on the demo scene: -1.29e-26 m^3 beside films of 6.4e-11 m^3
    check_atom_values(_snap([6.4e-11, -1.29246970711411e-26, 3e-11]), {"f_liquidFilmVolume": "nonneg"}, ())


@pytest.mark.parametrize("bad", [-1e-12, -6.4e-11, float("nan")])
def test_negative_or_nan_film_is_refused(bad):
    with pytest.raises(DumpFormatError, match="f_liquidFilmVolume"):
        check_atom_values(_snap([6.4e-11, bad, 3e-11]), {"f_liquidFilmVolume": "nonneg"}, ())


def test_a_lone_negative_value_is_refused():
    with pytest.raises(DumpFormatError, match="must be finite and >= 0"):
        check_atom_values(_snap([-1e-26, 0.0]), {"f_liquidFilmVolume": "nonneg"}, ())


def _snap2(film, share):
    data = np.column_stack([np.arange(1, len(film) + 1), np.asarray(film, float), np.asarray(share, float)])
    return Snapshot("atoms.1.txt", 1, BOX, (False, True, False),
                    ["id", "f_liquidFilmVolume", "f_liquidBridgeShare"], data, "atoms", 1)


RULES2 = {"f_liquidFilmVolume": "nonneg", "f_liquidBridgeShare": "nonneg"}


def test_films_all_in_bridges_roundoff_passes():
    # measured on tiny seed 4 at the first shear dump: every film went into bridges, the films
    # hold 0 or -1.29e-26 m^3 and the bridge shares ~6e-11 m^3: the liquid columns share a scale
    check_atom_values(_snap2([0.0, -1.29246970711411e-26, 0.0], [6.1e-11, 5.9e-11, 6.4e-11]), RULES2, ())


def test_films_all_in_bridges_real_negative_is_refused():
    with pytest.raises(DumpFormatError, match="f_liquidFilmVolume"):
        check_atom_values(_snap2([0.0, -1e-15, 0.0], [6.1e-11, 5.9e-11, 6.4e-11]), RULES2, ())

# SPDX-License-Identifier: GPL-2.0-or-later
"""Wet-contact numbers per height: counts of a hand-made snapshot, and the /contacts round trip."""
import numpy as np
import pytest

from coarse_grain.bridges import BridgeColumns
from coarse_grain.contacts import contact_profile, height_bins, snapshot_counts
from coarse_grain.dump_reader import Snapshot
from coarse_grain.hdf5 import FieldWriter, read_contacts

BOX = np.array([[-5.0, 5.0], [0.0, 4.0], [-1.0, 10.0]])
# id type x y z: four free particles (type 1) in slabs 0, 0, 1, 3 and a glued one (type 2) in slab 0
ATOMS = np.array([[1, 1, 0.0, 1.0, 0.5], [2, 1, 1.0, 1.0, 0.7], [3, 1, 0.0, 2.0, 1.5],
                  [4, 1, 0.0, 3.0, 3.5], [5, 2, -2.0, 1.0, 0.2]])
# xi yi zi xj yj zj idi idj periodic V_b: bridges 1-2 and 3-4 are wet, 1-5 is dry (V_b = 0)
BRIDGES = np.array([[0.0, 1.0, 0.5, 1.0, 1.0, 0.7, 1, 2, 0, 1e-3],
                    [0.0, 2.0, 1.5, 0.0, 3.0, 3.5, 3, 4, 0, 2e-3],
                    [0.0, 1.0, 0.5, -2.0, 1.0, 0.2, 1, 5, 0, 0.0]])


def snaps(step=100):
    a = Snapshot("atoms", step, BOX, (False, True, False), ["id", "type", "x", "y", "z"], ATOMS, "atoms")
    b = Snapshot("bridges", step, BOX, (False, True, False), [f"c[{k}]" for k in range(1, 11)], BRIDGES, "entries")
    return a, b


def test_height_bins_one_unit_each_at_least_four():
    assert np.allclose(height_bins(8.0), np.arange(9.0))
    assert height_bins(2.0).size == 5 and height_bins(2.0)[-1] == 2.0


def test_counts_of_one_snapshot():
    edges = np.arange(5.0)                                   # slabs [0,1), [1,2), [2,3), [3,4)
    n_part, n_ends = snapshot_counts(*snaps(), edges, (1,), BridgeColumns())
    assert n_part.tolist() == [2, 1, 0, 1]                   # the glued particle is not counted
    assert n_ends.tolist() == [2, 1, 0, 1]                   # each wet bridge at both ends; dry one not
    prof = contact_profile([snaps(100), snaps(200)], edges, (1,), BridgeColumns())
    assert prof.steps == [100, 200] and prof.n_particles.tolist() == [4, 2, 0, 2]
    nc = prof.contact_number
    assert nc[0] == 1.0 and nc[1] == 1.0 and np.isnan(nc[2]) and nc[3] == 1.0


def test_contacts_group_round_trip(tmp_path):
    edges = np.arange(5.0)
    prof = contact_profile([snaps()], edges, (1,), BridgeColumns())
    w = FieldWriter(tmp_path / "f.h5", 2, 2, 1.0, window_time=lambda steps: (0.0, 0.0))
    w.append({"Q": np.zeros((2, 2))}, {"liquid_in_domain": 0.0}, (0.0, 0.0))
    w.add_contacts(prof)
    w.close(np.array([0.5, 1.5]), np.array([0.5, 1.5]), {"dx": 1.0, "dz": 1.0}, xdmf=False)
    back = read_contacts(tmp_path / "f.h5")
    assert back.steps == [100] and back.types == (1,)
    assert np.array_equal(back.z_edges, edges) and np.array_equal(back.n_wet_ends, prof.n_wet_ends)
    np.testing.assert_array_equal(back.contact_number, prof.contact_number)


def test_no_contacts_group_reads_as_none(tmp_path):
    w = FieldWriter(tmp_path / "g.h5", 2, 2, 1.0, window_time=None)
    w.append({"Q": np.zeros((2, 2))}, {"liquid_in_domain": 0.0}, (0.0, 0.0))
    w.close(np.array([0.5, 1.5]), np.array([0.5, 1.5]), {"dx": 1.0, "dz": 1.0}, xdmf=False)
    assert read_contacts(tmp_path / "g.h5") is None


@pytest.mark.parametrize("bad", ["types", "steps"])
def test_damaged_contacts_group(tmp_path, bad):
    import h5py

    test_contacts_group_round_trip(tmp_path)
    with h5py.File(tmp_path / "f.h5", "a") as f:
        if bad == "types":
            del f["contacts"].attrs["types"]
        else:
            del f["contacts"]["steps"]
    with pytest.raises(ValueError, match="contacts lacks"):
        read_contacts(tmp_path / "f.h5")

"""Every C failure becomes a hydrofiber.Error with its code and the library's
message; bad arrays are refused with ValueError before reaching C."""
import math

import numpy as np
import pytest

import hydrofiber as hf
from conftest import SCENES, paper_system, s1_positions


def test_overlap_under_multipole_is_domain_error():
    x = np.array([[0.0, 0, 0], [0.5, 0, 0], [3, 0, 0]])  # beads 0 and 1 overlap (radius 0.5)
    with hf.Mobility("multipole") as m:
        with pytest.raises(hf.DomainError) as ei:
            m.matrix(x)
        assert ei.value.code == -11 and ei.value.name == "HF_EDOMAIN"
        assert "overlap" in ei.value.message and "beads 0 and 1" in ei.value.message
        assert isinstance(ei.value, hf.Error)
        with pytest.raises(hf.DomainError):
            m.apply(x, np.zeros((3, 3)))
    with hf.Mobility("rp") as m:  # the Rotne-Prager overlap form is defined for them
        assert np.all(np.isfinite(m.matrix(x)))


def test_create_errors():
    with pytest.raises(hf.InvalidArgumentError) as ei:
        hf.Mobility("stokeslet")
    assert ei.value.code == -1 and "stokeslet" in ei.value.message
    assert "known: rp" in ei.value.message  # the library's own create-time message
    with pytest.raises(hf.InvalidArgumentError):
        hf.Mobility("multipole", order=17)
    with pytest.raises(hf.InvalidArgumentError):
        hf.Mobility("rp", radius=-1.0)
    with pytest.raises(hf.InvalidArgumentError):
        hf.System(radius=0.0)
    with hf.System() as s:
        with pytest.raises(hf.InvalidArgumentError) as ei:
            hf.Stepper("dopri5", s, hf.Mobility("rp"))  # no beads
        assert "no beads" in str(ei.value)
    with paper_system() as s, hf.Mobility("rp") as m:
        with pytest.raises(hf.InvalidArgumentError):
            hf.Stepper("leapfrog", s, m)
        with pytest.raises(hf.InvalidArgumentError):
            hf.Stepper("dopri5", s, m, rtol=-1.0, atol=1e-8)


def test_not_supported():
    with hf.Mobility("rp") as m:
        with pytest.raises(hf.NotSupportedError) as ei:
            m.grand_matrix(s1_positions())
        assert ei.value.code == -4
        with pytest.raises(hf.NotSupportedError):
            m.set_order(4)


def test_bond_outside_window_is_domain_error():
    with paper_system() as s:
        x = s.positions
        x[1] += [0.2, 0, 0]  # stretch bond 0-1 beyond the window l0 +- 0.01
        with pytest.raises(hf.DomainError) as ei:
            s.forces(0.0, x)
        assert "bond" in ei.value.message


BAD_ARRAYS = [
    (np.zeros((3, 2)), "shape"),
    (np.zeros(9), "shape"),
    (np.zeros((0, 3)), "at least one row"),
    (np.zeros((3, 3), dtype=np.float32), "float64"),
    (np.zeros((3, 3), dtype=np.int64), "float64"),
    (np.zeros((3, 6))[:, ::2], "C-contiguous"),
    (np.asfortranarray(np.arange(9.0).reshape(3, 3)), "C-contiguous"),
    (np.array([[0, 0, 0], [1, np.nan, 0], [2, 0, 0]]), "non-finite"),
    (np.array([[0, 0, 0], [1, np.inf, 0], [2, 0, 0]]), "non-finite"),
    ([[0, 0, "a"]], "real numbers"),
]


@pytest.mark.parametrize("x,why", BAD_ARRAYS)
def test_bad_arrays_are_value_errors(x, why):
    with hf.Mobility("rp") as m:
        n0 = m.num_evaluations
        with pytest.raises(ValueError, match=why) as ei:
            m.matrix(x)
        assert not isinstance(ei.value, hf.Error)
        with pytest.raises(ValueError, match=why):
            m.apply(x, np.zeros((3, 3)))
        assert m.num_evaluations == n0  # refused before reaching C


def test_bad_forces_and_positions():
    x = s1_positions()
    with hf.Mobility("rp") as m:
        with pytest.raises(ValueError, match=r"shape \(8, 3\)"):
            m.apply(x, np.zeros((7, 3)))
        with pytest.raises(ValueError, match="non-finite"):
            m.apply(x, np.full((8, 3), np.nan))
    with paper_system() as s:
        with pytest.raises(ValueError, match=r"shape \(4, 3\)"):
            s.positions = np.zeros((5, 3))
        with pytest.raises(ValueError, match="finite"):
            s.radius = math.inf
        with pytest.raises(ValueError):
            s.add_fene(True, 1.01, 0.01)


def test_lists_are_accepted():
    with hf.Mobility("free") as m:
        assert m.apply([[0, 0, 0]], [[1, 2, 3]]).shape == (1, 3)


def test_closed_handles_raise():
    m = hf.Mobility("rp")
    m.close()
    m.close()  # idempotent
    with pytest.raises(hf.InvalidArgumentError, match="closed"):
        m.matrix(s1_positions())
    s = paper_system()
    st = hf.Stepper("rk4", s, hf.Mobility("rp"))
    s.close()  # closes the stepper first
    assert st.closed
    with pytest.raises(hf.InvalidArgumentError, match="closed"):
        st.step(0.0, 1.0)


def test_scene_errors(tmp_path):
    bad = tmp_path / "bad.scene"
    bad.write_text("radius = 0.5\nviscocity = 1\n")
    with pytest.raises(hf.ParseError) as ei:
        hf.Scene(bad)
    assert ei.value.code == -14 and "bad.scene:2" in ei.value.message
    with pytest.raises(hf.FileError):
        hf.Scene(tmp_path / "missing.scene")
    with hf.Scene(f"{SCENES}/S1.scene") as sc:
        with pytest.raises(hf.Error) as ei:
            sc.set("no_such_key", 1)
        assert "no_such_key" in ei.value.message
        with pytest.raises(hf.Error):
            sc.set("t_end", "soon")
        with pytest.raises(ValueError):
            sc.set("t_end", [1])
    with pytest.raises(hf.Error):
        hf.run_scene(f"{SCENES}/S1.scene", mobility="nonsense")


def test_error_classes():
    for code in range(-1, -15, -1):
        cls = hf.error_class(code)
        assert issubclass(cls, hf.Error) and cls.code == code
        assert cls.__doc__ and hf.strerror(code) != "unknown status"
    assert hf.error_class(-99) is hf.Error

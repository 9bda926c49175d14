"""Systems, potentials and steppers: positions are copies, the Python path
through System/Stepper reproduces the scene run of the C library exactly."""
import os

import numpy as np
import pytest

import hydrofiber as hf
from conftest import SCENES, paper_system


def test_positions_are_copies():
    with paper_system() as s:
        x = s.positions
        assert x.shape == (4, 3) and x.flags.owndata
        x[0, 0] = 99.0
        assert s.positions[0, 0] != 99.0
        y = s.positions + [0.0, 0.0, 1.0]
        s.positions = y
        assert np.array_equal(s.positions, y)


def test_fibers_and_observables():
    with hf.System() as s:
        x = np.array([[0, 0, 0], [1.01, 0, 0], [2.02, 0, 0]], dtype=float)
        assert s.add_fiber(x) == 0
        assert s.add_straight_fiber((0, 3, 1), np.pi / 2, 0.0, 3, 1.01) == 1
        assert (s.num_fibers, s.num_beads, s.fiber_range(1)) == (2, 6, (3, 3))
        np.testing.assert_allclose(s.fiber_centre(0), [1.01, 0, 0], rtol=1e-15)
        np.testing.assert_allclose(s.fiber_end_to_end(1), [2.02, 0, 0], atol=1e-15)
        th, ph = s.fiber_angles(0)
        assert th == pytest.approx(np.pi / 2) and ph == 0.0
        dH, dZ, dth = s.pair_separation(0, 1)
        assert dH == pytest.approx(np.hypot(1.01, 3.0)) and dZ == pytest.approx(-1.0)
        assert dth == pytest.approx(0.0, abs=1e-15)
        assert s.pair_end_distance(0, 1) == pytest.approx(np.sqrt(1.01**2 + 9 + 1))
        assert s.pair_aligned_residuals(0, 1).shape == (4,)
        with pytest.raises(hf.DimensionError):
            s.fiber_range(2)
        s.add_fiber([[5, 5, 5]])
        with pytest.raises(hf.UndefinedError):
            s.fiber_angles(2)


def test_energy_forces_jacobian():
    with paper_system() as s:
        x = s.positions
        x[0] += [0.003, -0.002, 0.001]
        s.positions = x
        f = s.forces()
        assert np.sum(f[:, 2]) == pytest.approx(-1.0)  # internal forces cancel; weight 4 x 1/4
        J = s.force_jacobian()
        v = np.random.default_rng(2).standard_normal((4, 3))
        np.testing.assert_allclose(s.force_jvp(v).ravel(), J @ v.ravel(), rtol=1e-10, atol=1e-12)
        h = 1e-6  # the forces are minus the gradient of the energy
        e = np.array([[0.0, 0, 0], [h, 0, 0], [0, 0, 0], [0, 0, 0]])
        dE = (s.energy(x + e) - s.energy(x - e)) / (2 * h)
        assert -dE == pytest.approx(f[1, 0], rel=1e-6, abs=1e-8)
        assert s.num_potentials == 3


def test_python_path_equals_scene_run(tmp_path):
    """System, Mobility and Stepper built from the scene and integrated from
    Python end bit-identical to hf_scene_run's final.scene (%.17g)."""
    with hf.Scene(f"{SCENES}/S1.scene") as sc:
        sc["t_end"] = 30
        sc["mobility"] = "rp"
        sc.run(tmp_path)
        system, mobility, stepper = sc.build()
        with system, mobility, stepper:
            rows = []
            res = stepper.integrate(0.0, 30.0, 1.0, lambda s, t, k: rows.append(s.pair_separation(0, 1)))
            x = system.positions
            stats = stepper.stats()
    final = [line.split() for line in open(tmp_path / "final.scene") if line[:1] in "-0123456789"]
    xf = np.array([[float(v) for v in r] for r in final if len(r) == 3])
    assert np.array_equal(x, xf)
    obs = hf.read_observables(tmp_path / "observables.csv")
    np.testing.assert_allclose([r[0] for r in rows], obs["dH"], rtol=1e-11)  # the file's 12 digits
    rec = hf.read_run_record(tmp_path / "run.txt")
    assert res.t == rec["t_final"] and stats["steps"] == rec["steps"]
    assert stats["mobility_matrices"] == rec["mobility_matrices"]


def test_stepper_settings_and_step():
    with paper_system() as s, hf.Mobility("rp") as m:
        with hf.Stepper("ros34pw2", s, m, rtol=1e-7, atol=1e-9, gap_floor=0.0,
                        mobility_reuse=False, dense_output=False, stop_end_distance=0.0) as st:
            assert (st.name, st.order, st.is_adaptive) == ("ros34pw2", 3, True)
            assert (st.gap_floor, st.mobility_reuse, st.dense_output) == (0.0, False, False)
            t = st.step(0.0, 1.0)
            assert 0.0 < t <= 1.0 and st.num_steps == 1 and st.stats()["jacobian_evals"] >= 1
        with hf.Stepper("rk4", s, m, dt=0.05) as st:
            assert st.step(0.0, 1.0) == pytest.approx(0.05)
            with pytest.raises(hf.NotSupportedError):
                st.dense_output = True
        with pytest.raises(ValueError, match="together"):
            hf.Stepper("dopri5", s, m, rtol=1e-6)


def test_checkpoint_round_trip(tmp_path):
    path = os.fspath(tmp_path / "ck")
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st:
        t = st.integrate(0.0, 2.0).t
        st.save_checkpoint(t, path)
        st.integrate(t, 4.0)
        x4 = s.positions
        assert st.load_checkpoint(path) == 2.0
        st.integrate(2.0, 4.0)
        assert np.array_equal(s.positions, x4)
        with pytest.raises(hf.FileError):
            st.load_checkpoint(tmp_path / "none")


def test_help_is_enough():
    """Every public name has a docstring (help() is where a user starts)."""
    for name in hf.__all__:
        obj = getattr(hf, name)
        if callable(obj) or isinstance(obj, type):
            assert obj.__doc__ and obj.__doc__.strip(), name
    for cls in (hf.System, hf.Mobility, hf.Stepper, hf.Scene):
        for attr, member in vars(cls).items():
            if not attr.startswith("_") and (callable(member) or isinstance(member, property)):
                assert member.__doc__, f"{cls.__name__}.{attr}"


def test_changing_the_system_resets_its_steppers():
    """After system.positions = x0 the stepper starts afresh (hf_stepper_reset):
    the rerun is bit-identical to the first run, not continued with stale stages."""
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st:
        x0 = s.positions
        st.integrate(0.0, 5.0)
        x5, n5 = s.positions, st.num_steps
        s.positions = x0
        assert st.num_steps == 0
        st.integrate(0.0, 5.0)
        assert np.array_equal(s.positions, x5) and st.num_steps == n5
        st.close()
        s.positions = x0  # a closed stepper is no longer reset (nor an error)

"""Python force callbacks, observers and progress callbacks: called with the
right arguments, and exceptions raised inside them propagated, not swallowed."""
import numpy as np
import pytest

import hydrofiber as hf
from conftest import SCENES, WEIGHT, paper_system


class Boom(Exception):
    pass


def test_force_callback_equals_constant_force():
    with paper_system() as ref, paper_system() as s:
        s.clear_potentials()
        s.add(hf.Fene(14.544, 1.01, 0.01)).add(hf.Bending(0.91809, 1.01))
        seen = []

        def gravity(t, x, f):
            seen.append((t, x.shape, x.flags.writeable))
            f[:, 2] -= WEIGHT

        s.force_fn = gravity
        assert s.force_fn is gravity
        assert np.array_equal(s.forces(2.5), ref.forces(2.5))
        assert seen == [(2.5, (4, 3), False)]
        # the same trajectory as with the potential, bit for bit
        with hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st, \
                hf.Mobility("rp") as m2, hf.Stepper("dopri5", ref, m2) as st2:
            st.integrate(0.0, 5.0)
            st2.integrate(0.0, 5.0)
            assert np.array_equal(s.positions, ref.positions)
        s.force_fn = None
        assert s.force_fn is None and not np.array_equal(s.forces(0.0), ref.forces(0.0))


def test_force_callback_exception_propagates():
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("ros34pw2", s, m) as st:
        calls = []

        def bad(t, x, f):
            calls.append(t)
            if t > 1.0:
                raise Boom(f"at t = {t}")

        s.force_fn = bad
        with pytest.raises(Boom, match="at t = ") as ei:
            st.integrate(0.0, 10.0, 0.5)
        assert isinstance(ei.value.__cause__, hf.UserStopError)  # what C said about it
        assert 0.0 < ei.value.t <= 1.0 < max(calls)  # the last accepted time, before the raise
        x_stop = s.positions
        assert np.all(np.isfinite(x_stop))
        with pytest.raises(Boom):
            s.forces(5.0)
        s.force_fn = lambda t, x, f: None
        st.reset()
        st.integrate(ei.value.t, 2.0)  # usable again after the failure


def test_force_callback_bad_return_and_step_request():
    with paper_system() as s:
        s.force_fn = lambda t, x, f: "yes"
        with pytest.raises(TypeError, match="force_fn must return"):
            s.forces(0.0)
        s.force_fn = lambda t, x, f: 1  # ask for a smaller step
        with hf.Mobility("rp") as m, hf.Stepper("rk4", s, m, dt=0.1) as st:
            with pytest.raises(hf.StepError):
                st.step(0.0, 1.0)
        s.force_fn = lambda t, x, f: -1  # ask to stop
        with pytest.raises(hf.UserStopError):
            s.forces(0.0)


def test_observer_called_at_output_times():
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st:
        rows = []

        def obs(system, t, k):
            assert system is s
            rows.append((t, k, system.fiber_centre(0)[2]))

        res = st.integrate(0.0, 3.0, 0.5, obs)
        assert res == (3.0, hf.StopReason.T_END)
        assert [r[1] for r in rows] == list(range(7))
        assert [r[0] for r in rows] == [k * 0.5 for k in range(7)]
        assert rows[-1][2] == s.fiber_centre(0)[2] < rows[0][2]  # it settles


def test_observer_stop_and_exception():
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st:
        res = st.integrate(0.0, 10.0, 1.0, lambda system, t, k: 1 if k == 2 else None)
        assert res.stop_reason == hf.StopReason.OBSERVER and res.t == 2.0
        st.reset()

        seen = []

        def obs(system, t, k):
            seen.append((t, k))
            if k == 3:
                raise Boom("observer")

        with pytest.raises(Boom, match="observer") as ei:
            st.integrate(res.t, 10.0, 1.0, obs)
        assert seen == [(2.0, 2), (3.0, 3)]  # k counts from t = 0: t = k dt_out
        # the system holds the last accepted state (dense output: the end of the step past t = 3)
        assert ei.value.t >= 3.0 and st.stats()["last_dt"] > 0
        with pytest.raises(hf.UserStopError):
            st.integrate(ei.value.t, 10.0, 1.0, lambda system, t, k: -1)
        with pytest.raises(KeyboardInterrupt):  # not only Exception subclasses
            st.integrate(ei.value.t, 10.0, 1.0, lambda system, t, k: (_ for _ in ()).throw(KeyboardInterrupt))


def test_progress_callback(tmp_path):
    with hf.Scene(f"{SCENES}/S1.scene") as sc:
        sc["t_end"] = 20
        sc["mobility"] = "rp"
        seen = []
        t, why = sc.run(tmp_path / "a", lambda t, t_end: seen.append((t, t_end)))
        assert (t, why) == (20.0, hf.StopReason.T_END) and seen and seen[-1][1] == 20.0

        def bad(t, t_end):
            if t > 5:
                raise Boom("progress")

        with pytest.raises(Boom, match="progress"):
            sc.run(tmp_path / "b", bad)
        with pytest.raises(hf.UserStopError):
            hf.run_scene(f"{SCENES}/S1.scene", mobility="rp", t_end=20, progress=lambda t, te: t > 5)

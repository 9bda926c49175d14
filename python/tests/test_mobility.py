"""Mobility from Python equals the C path bit for bit: the CLI's %.17g output
of the same library (hydrofiber mobility) is read back exactly."""
import numpy as np
import pytest

import hydrofiber as hf
from conftest import A_RADIUS, ETA, run_cli, s1_positions


def cli_matrix(cli, x, *args):
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in x) + "\n"
    out = run_cli(cli, "mobility", *args, "--radius", repr(A_RADIUS), "--viscosity", repr(ETA),
                  input_text=text)
    return np.array([[float(v) for v in line.split()] for line in out.splitlines() if line.strip()])


CASES = [
    ("rp", {}, ["--model", "rp"]),
    ("free", {}, ["--model", "free"]),
    ("multipole", {"order": 3, "lubrication": True}, ["--model", "multipole", "--order", "3"]),
    ("multipole", {"order": 2, "lubrication": False},
     ["--model", "multipole", "--order", "2", "--lubrication", "off"]),
]


@pytest.mark.parametrize("model,kw,args", CASES)
def test_s1_matrix_equals_cli(cli, model, kw, args):
    x = s1_positions()
    with hf.Mobility(model, A_RADIUS, ETA, **kw) as m:
        M = m.matrix(x)
    ref = cli_matrix(cli, x, *args)
    assert M.shape == (24, 24) == ref.shape
    assert np.array_equal(M, ref)  # same library, same numbers: no tolerance


def test_grand_matrix_equals_cli(cli):
    x = s1_positions()
    with hf.Mobility("multipole", A_RADIUS, ETA, order=3) as m:
        G = m.grand_matrix(x)
    ref = cli_matrix(cli, x, "--model", "multipole", "--grand")
    assert G.shape == (48, 48) and np.array_equal(G, ref)
    # its translational block, bead by bead (U_i against F_j), is the mobility matrix
    with hf.Mobility("multipole", A_RADIUS, ETA, order=3) as m:
        M = m.matrix(x)
    idx = np.concatenate([np.arange(6 * i, 6 * i + 3) for i in range(8)])
    np.testing.assert_allclose(G[np.ix_(idx, idx)], M, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("model", ["rp", "free", "multipole"])
def test_apply_is_matrix_times_forces(model):
    x = s1_positions()
    f = np.random.default_rng(1).standard_normal(x.shape)
    with hf.Mobility(model, A_RADIUS, ETA) as m:
        u = m.apply(x, f)
        M = m.matrix(x)
    assert u.shape == (8, 3) and u.dtype == np.float64
    np.testing.assert_allclose(u.ravel(), M @ f.ravel(), rtol=1e-10, atol=1e-14 * np.abs(M).max())


def test_free_draining_is_stokes_drag():
    x = np.array([[0.0, 0, 0], [3.0, 0, 0]])
    with hf.Mobility("free", 0.5, 2.0) as m:
        M = m.matrix(x)
    assert np.array_equal(M, np.eye(6) / (6 * np.pi * 2.0 * 0.5))


def test_properties_and_settings():
    with hf.Mobility("multipole", order=4, lubrication=False) as m:
        assert (m.name, m.order, m.lubrication, m.lubrication_cutoff) == ("multipole", 4, False, 0.0)
        m.set_lubrication(True)
        m.set_lubrication_tolerance(1e-8)
        assert m.lubrication and m.lubrication_cutoff > 2.0
        assert 0.0 < m.lubrication_achieved_tolerance <= 1e-8
        n0 = m.num_evaluations
        m.matrix(s1_positions())
        assert m.num_evaluations == n0 + 1
    with hf.Mobility("rpy") as m:  # alias; order and lubrication ignored
        assert (m.name, m.order, m.lubrication_achieved_tolerance) == ("rp", 0, 0.0)


def test_solver_settings_iterative_against_dense():
    """The matrix-free path through Python: within its tolerance of the dense
    path, tighter when asked; the same bits on two threads; bad settings raise."""
    rng = np.random.default_rng(5)
    x = np.array([[2.2 * i, 0.3 * (i % 3), 0.1 * (i % 2)] for i in range(12)]) * A_RADIUS
    f = rng.uniform(-1, 1, (12, 3))
    with hf.Mobility("multipole", A_RADIUS, ETA) as m:
        assert m.solver(12) == "dense" and m.solver_tolerance == 1e-6 and m.threads == 1
        ud = m.apply(x, f)
        m.set_solver("iterative")
        assert m.solver(12) == "iterative"
        ui = m.apply(x, f)
        assert m.solver_iterations > 0 and m.far_field_order == 0  # 12 beads: every pair exactly
        assert np.max(np.abs(ui - ud)) <= 1e-6 * np.max(np.abs(ud))
        m.set_solver_tolerance(1e-12)
        ut = m.apply(x, f)
        assert np.max(np.abs(ut - ud)) <= 1e-11 * np.max(np.abs(ud))
        m.set_threads(2)
        assert m.threads == 2
        assert np.array_equal(m.apply(x, f), ut)
        with pytest.raises(hf.InvalidArgumentError):
            m.set_solver("fast")
        with pytest.raises(hf.InvalidArgumentError):
            m.set_solver_tolerance(0.5)
        with pytest.raises(hf.InvalidArgumentError):
            m.set_threads(0)
        with pytest.raises(ValueError):
            m.set_threads(1.5)
    with hf.Mobility("rp", A_RADIUS, ETA) as r:  # accepted and ignored
        r.set_solver("iterative")
        assert r.solver(4) == "" and r.solver_tolerance == 0.0

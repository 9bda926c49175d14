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

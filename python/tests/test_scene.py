"""run_scene returns what `hydrofiber run` writes, and never overwrites a
previous run's files without being asked (issue 13 §1)."""
import os

import numpy as np
import pytest

import hydrofiber as hf
from conftest import SCENES, run_cli

S1 = os.path.join(SCENES, "S1.scene")


def test_run_scene_equals_cli_run(cli, tmp_path):
    run_cli(cli, "run", S1, "--out", os.fspath(tmp_path / "cli"), "--t-end", "20", "--dt-out", "2",
            "--mobility", "rp")
    res = hf.run_scene(S1, t_end=20, dt_out=2, mobility="rp")
    header = open(tmp_path / "cli" / "observables.csv").readline().strip().split(",")
    assert [k for k in res if k != "stats"] == header
    ref = hf.read_observables(tmp_path / "cli" / "observables.csv")
    for k in header:
        assert res[k].dtype == np.float64 and res[k].ndim == 1 and res[k].flags.c_contiguous
        assert np.array_equal(res[k], ref[k]), k
    assert np.array_equal(res["t"], np.arange(0.0, 20.1, 2.0))
    st = res["stats"]
    assert st["stop_reason"] == "t_end" and st["t_final"] == 20.0 and st["mobility_model"] == "rp"
    assert st["steps"] == hf.read_run_record(tmp_path / "cli" / "run.txt")["steps"] > 0
    assert st["mobility"] == "rp" and st["t_end"] == 20.0 and st["beads"] == 8


def test_out_refuses_previous_run(tmp_path):
    out = tmp_path / "run"
    first = hf.run_scene(S1, out, t_end=5, mobility="rp")
    assert (out / "observables.csv").exists() and (out / "final.scene").exists()
    before = (out / "observables.csv").read_bytes()
    with pytest.raises(hf.OutputExistsError) as ei:
        hf.run_scene(S1, out, t_end=10, mobility="rp")
    msg = str(ei.value)
    assert "overwrite=True" in msg and "resume=True" in msg and "observables.csv" in msg
    assert isinstance(ei.value, FileExistsError) and isinstance(ei.value, hf.Error)
    assert (out / "observables.csv").read_bytes() == before  # nothing touched
    # a lone leftover file counts too
    (out / "observables.csv").unlink()
    (out / "final.scene").unlink()
    with pytest.raises(hf.OutputExistsError, match="run.txt"):
        hf.run_scene(S1, out, t_end=10, mobility="rp")
    (out / "notes.txt").write_text("mine")
    second = hf.run_scene(S1, out, overwrite=True, t_end=10, mobility="rp")
    assert second["t"][-1] == 10.0 and np.array_equal(second["t"][:6], first["t"])
    assert (out / "notes.txt").read_text() == "mine"  # only the run's own files are replaced
    with pytest.raises(ValueError):
        hf.run_scene(S1, out, overwrite=True, resume=True)


def test_empty_or_absent_out_is_fine(tmp_path):
    (tmp_path / "empty").mkdir()
    assert hf.run_scene(S1, tmp_path / "empty", t_end=2, mobility="free")["t"][-1] == 2.0
    assert hf.run_scene(S1, tmp_path / "new", t_end=2, mobility="free")["t"][-1] == 2.0


def test_resume_continues_a_checkpointed_run(tmp_path):
    full = hf.run_scene(S1, tmp_path / "full", t_end=40, mobility="rp", checkpoint_every=10)
    part = tmp_path / "part"
    hf.run_scene(S1, part, t_end=25, mobility="rp", checkpoint_every=10)
    res = hf.run_scene(S1, part, resume=True, t_end=40, mobility="rp", checkpoint_every=10)
    for k in res:
        if k != "stats":
            assert np.array_equal(res[k], full[k]), k
    assert (part / "observables.csv").read_bytes() == (tmp_path / "full" / "observables.csv").read_bytes()
    with pytest.raises(hf.Error):
        hf.run_scene(S1, tmp_path / "nothing", resume=True)


def test_failed_run_keeps_partial_result(tmp_path):
    with pytest.raises(hf.Error) as ei:  # a fixed Euler step far too large for the springs
        hf.run_scene(S1, tmp_path / "x", t_end=50, mobility="rp", stepper="euler", dt=5)
    e = ei.value
    assert "run stopped" in e.message
    assert e.result is not None and e.result["stats"]["stop_reason"] == "failed"


def test_scene_keys_round_trip(tmp_path):
    with hf.Scene(S1) as sc:
        assert sc.num_fibers == 2 and sc["mobility"] == "multipole"
        sc["rtol"] = 1e-7
        sc["lubrication"] = False
        sc["t_end"] = 1.0 / 3.0
        assert sc["rtol"] == "1e-07" and sc["lubrication"] == "off"
        assert float(sc["t_end"]) == 1.0 / 3.0
        sc.write(tmp_path / "copy.scene")
    with hf.Scene(tmp_path / "copy.scene") as sc2:
        assert float(sc2["t_end"]) == 1.0 / 3.0 and sc2.num_fibers == 2
    with hf.Scene.from_string("mobility = rp\nfiber 4 0 0 0 90 0\n") as sc3:
        assert sc3.num_fibers == 1 and sc3["mobility"] == "rp"

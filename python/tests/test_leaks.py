"""No handle leak over 10 000 create/destroy cycles: the live-handle count
returns to zero and the resident memory does not grow."""
import gc

import numpy as np

import hydrofiber as hf
from conftest import paper_system

CYCLES = 10_000


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def cycle_with_close():
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("ros34pw2", s, m) as st:
        s.force_fn = lambda t, x, f: None
        st.step(0.0, 0.1)


def cycle_dropped():
    # no close(): the finalisers destroy the handles when the objects go
    s = paper_system()
    st = hf.Stepper("dopri5", s, hf.Mobility("rp"))
    del s, st


def run_cycles(fn):
    for _ in range(200):  # warm up allocators and caches
        fn()
    gc.collect()
    before = rss_kib()
    for _ in range(CYCLES):
        fn()
    gc.collect()
    assert hf.live_handles() == {}
    return rss_kib() - before


def test_no_leak_with_close():
    assert run_cycles(cycle_with_close) < 2048  # KiB; a leaked stepper alone is ~10 KiB a cycle


def test_no_leak_with_finalisers():
    assert run_cycles(cycle_dropped) < 2048


def test_multipole_cycles():
    # building the multipole tables takes ~10 ms: 200 cycles, each holding its tables
    def fn():
        with hf.Mobility("multipole", order=3) as m:
            m.matrix(np.array([[0.0, 0, 0], [1.01, 0, 0]]))
    for _ in range(20):
        fn()
    before = rss_kib()
    for _ in range(200):
        fn()
    assert hf.live_handles() == {} and rss_kib() - before < 2048


def test_scene_cycles():
    def fn():
        with hf.Scene.from_string("mobility = rp\nfiber 4 0 0 0 90 0\n") as sc:
            s, m, st = sc.build()
            st.close(), m.close(), s.close()
    assert run_cycles(fn) < 2048


def test_live_count_counts():
    s = paper_system()
    m = hf.Mobility("rp")
    assert hf.live_handles() == {"system": 1, "mobility": 1}
    st = hf.Stepper("euler", s, m)
    assert hf.live_handles()["stepper"] == 1
    del st
    gc.collect()
    assert hf.live_handles() == {"system": 1, "mobility": 1}
    s.close(), m.close()
    assert hf.live_handles() == {} and np.all(np.isfinite([1.0]))

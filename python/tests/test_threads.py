"""Long C calls release the GIL: Python threads run while the library
computes, and separate handles in separate threads give the serial results."""
import threading
import time

import numpy as np

import hydrofiber as hf
from conftest import A_RADIUS, ETA


def long_positions(n=60):
    return np.array([[1.01 * i, 0.0, 0.0] for i in range(n)])


def test_gil_released_during_a_long_call():
    x = long_positions()
    with hf.Mobility("multipole", A_RADIUS, ETA) as m:
        t0 = time.perf_counter()
        m.matrix(x)
        alone = time.perf_counter() - t0
        ticks = 0
        done = threading.Event()
        th = threading.Thread(target=lambda: (m.matrix(x), done.set()))
        t0 = time.perf_counter()
        th.start()
        while not done.is_set():
            ticks += 1  # this loop runs only while the C call has let go of the GIL
            time.sleep(0.001)
        th.join()
    assert alone > 0.02, "the call is too short to show anything"
    assert ticks >= 5, f"main thread ran {ticks} times during a {alone:.2f} s call"


def test_separate_handles_in_threads_match_serial():
    rng = np.random.default_rng(3)
    xs = [long_positions(30) + rng.uniform(-0.1, 0.1, (30, 3)) * [0, 1, 1] for _ in range(4)]
    serial = [hf.Mobility("multipole", A_RADIUS, ETA).matrix(x) for x in xs]
    out = [None] * 4

    def work(i):
        with hf.Mobility("multipole", A_RADIUS, ETA) as m:
            out[i] = m.matrix(xs[i])

    ths = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    for a, b in zip(out, serial):
        assert np.array_equal(a, b)


def test_callbacks_from_a_worker_thread():
    """A force callback runs in the thread that called into C, holding the GIL."""
    from conftest import paper_system
    names = []
    with paper_system() as s, hf.Mobility("rp") as m, hf.Stepper("dopri5", s, m) as st:
        s.force_fn = lambda t, x, f: names.append(threading.current_thread().name)
        th = threading.Thread(target=lambda: st.integrate(0.0, 1.0), name="worker")
        th.start()
        th.join()
    assert names and set(names) == {"worker"}

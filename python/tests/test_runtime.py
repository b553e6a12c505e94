"""Memory over many renders, threads, Ctrl-C."""
import os
import signal
import threading
import time

import numpy as np
import pytest

import holo

TINY = {"slm.width": 320, "slm.height": 180, "render.points": 1000, "render.seed": 3}


def rss_bytes():
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_leak_over_100_renders():
    renderer = holo.Renderer(TINY)
    for frame in range(10):  # warm: scene, tables, FFT plans, allocator pools
        renderer.render_frame(frame)
    before = rss_bytes()
    for frame in range(100):
        maps = renderer.render_frame(frame % 4)
        del maps
    grown = rss_bytes() - before
    # One leaked frame of phase maps is 173 kB: 100 of them would be 17 MB.
    assert grown < 4 << 20, f"RSS grew by {grown / 2**20:.1f} MiB over 100 renders"


def test_two_renderers_in_two_threads_match_one_after_the_other():
    frames = range(4)
    configs = [TINY, dict(TINY, **{"render.seed": 11})]
    sequential = [[holo.Renderer(c).render_frame(f) for f in frames] for c in configs]
    results = [None, None]

    def work(k):
        renderer = holo.Renderer(configs[k])
        results[k] = [renderer.render_frame(f) for f in frames]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        for f in frames:
            np.testing.assert_array_equal(results[k][f], sequential[k][f])


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals need the main thread")
def test_ctrl_c_interrupts_a_long_render():
    renderer = holo.Renderer({"slm.width": 1920, "slm.height": 1080, "render.points": 400000})
    timer = threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        renderer.render_frame(0)
    interrupted = time.monotonic() - start
    timer.join()
    assert interrupted < 0.1 + 0.25, f"KeyboardInterrupt came {interrupted:.2f} s after the start"
    # The renderer still works (after the abandoned frame finishes in the background).
    renderer.set({"slm.width": 64, "slm.height": 48, "render.points": 100})
    assert renderer.render_frame(0).shape == (3, 48, 64)

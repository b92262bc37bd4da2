"""The GIL is released while rendering, Ctrl-C and CancelToken stop a render quickly, and 200
renders do not grow the process."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

import dvrx


def test_gil_is_released(long_scene):
    """A second Python thread keeps counting while the main thread renders."""
    counts = {"during": 0}
    rendering = threading.Event()
    done = threading.Event()

    def count():
        rendering.wait()
        while not done.is_set():
            counts["during"] += 1

    t = threading.Thread(target=count)
    t.start()
    rendering.set()
    # 1024² so that the render lasts long enough to count in, however fast it has become (about
    # 0.65 s on one core here; at 512² it fell to 0.16 s, below what the test relied on).
    big = dvrx.Scene.load(long_scene.path, size=(1024, 1024))
    r = dvrx.render(big, "ray-face-data", threads=1, metrics="none")
    done.set()
    t.join()
    # Held GIL: the counter runs only in the 20 ms poll windows' gaps (a few hundred at most);
    # released, it counts millions a second.
    assert r.seconds > 0.1
    assert counts["during"] > 100_000, counts


def test_render_in_a_thread_leaves_python_running(demo):
    result = {}
    t = threading.Thread(target=lambda: result.update(r=dvrx.render(demo, "ray-exact")))
    t.start()
    ticks = 0
    while t.is_alive():
        ticks += 1
    t.join()
    assert result["r"].rgba.shape == (32, 40, 4)
    assert ticks > 1000


def _interrupt_after(seconds, how):
    def fire():
        if how == "signal":
            os.kill(os.getpid(), signal.SIGINT)  # what Ctrl-C sends
        else:
            import _thread

            _thread.interrupt_main()

    timer = threading.Timer(seconds, fire)
    timer.start()
    return timer


@pytest.mark.parametrize("how", ["signal", "interrupt_main"])
def test_ctrl_c_cancels_the_render(long_scene, how):
    t0 = time.monotonic()
    timer = _interrupt_after(0.3, how)
    with pytest.raises(KeyboardInterrupt):
        dvrx.render(long_scene, "ray-exact", threads=1)  # several seconds uninterrupted
    elapsed = time.monotonic() - t0
    timer.join()
    assert elapsed < 0.3 + 1.0, elapsed
    # The module is usable again at once.
    assert dvrx.render(long_scene, "ray-face-data", metrics="none").rgba.shape == (512, 512, 4)


def test_ctrl_c_cancels_a_comparison(long_scene):
    t0 = time.monotonic()
    timer = _interrupt_after(0.3, "signal")
    with pytest.raises(KeyboardInterrupt):
        dvrx.compare(long_scene, "ray-exact", "proj-gouraud", threads=1)
    timer.join()
    assert time.monotonic() - t0 < 1.3


def test_cancel_token(long_scene):
    token = dvrx.CancelToken()
    timer = threading.Timer(0.3, token.cancel)
    t0 = time.monotonic()
    timer.start()
    with pytest.raises(dvrx.Cancelled):
        dvrx.render(long_scene, "ray-exact", threads=1, cancel=token)
    assert time.monotonic() - t0 < 1.3
    assert token.cancelled
    with pytest.raises(dvrx.Cancelled):  # still cancelled: stops before the first tile
        dvrx.render(long_scene, "ray-face-data", cancel=token)
    token.reset()
    assert not token.cancelled
    assert "not cancelled" in repr(token)


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_leak_over_200_renders(tiny):
    def once():
        r = dvrx.render(tiny, "ray-face-data")
        _ = r.rgba, r.layers, r.stats, r.attributes
        return r

    for _ in range(20):  # warm-up: registry, Embree, TBB, allocator pools
        once()
    before = _rss_bytes()
    for _ in range(200):
        once()
    for _ in range(20):
        dvrx.compare(tiny, "ray-face-data", "proj-face-data").layers
    growth = _rss_bytes() - before
    # One render's result is ~30 KB: 200 leaked ones would be > 6 MB.
    assert growth < 4 * 2**20, f"RSS grew by {growth / 2**20:.1f} MiB"

"""Ctrl-C stops the work at a safe point (rockcd.core.interrupt).

With Python's default handler a KeyboardInterrupt raised while ctypes
converts a call's arguments came out as ctypes.ArgumentError, and a sweep
recorded the case as failed and went on; these tests pin the deferral that
replaced it.
"""

import os
import signal
import threading
import time

import pytest

import rockcd
from rockcd.core import interrupt
from rockcd.core.interrupt import checkpoint, interrupt_guard, protected
from rockcd.solver_ext import World, make_settings
from test_solver_input import _good_arrays


def _sigint():
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(0.01)  # the handler runs in the main thread at the next bytecode


def test_a_signal_inside_protected_waits_for_the_checkpoint():
    before = signal.getsignal(signal.SIGINT)
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with protected():
            _sigint()
            # a call into the solver after the signal: no ArgumentError, no interrupt inside it
            w = World(make_settings(), _good_arrays())
            w.advance(2)
            assert w.step_count == 2 and interrupt.pending() == signal.SIGINT
            w.close()
            reached.append("solver")
            checkpoint()
            reached.append("after the checkpoint")
    assert reached == ["solver"]
    assert signal.getsignal(signal.SIGINT) is before and interrupt.pending() is None


def test_the_end_of_the_outermost_block_raises_after_its_work():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with protected():
            with protected():
                _sigint()
                done.append("inner")   # the inner block's end does not raise
            done.append("outer")       # nor does the work after it
    assert done == ["inner", "outer"]


def test_outside_protected_a_signal_raises_at_once_and_again_at_the_next_safe_point():
    with interrupt_guard():
        with pytest.raises(KeyboardInterrupt):
            _sigint()
        # a first KeyboardInterrupt lost (as in a garbage-collection callback) is raised again
        assert interrupt.pending() == signal.SIGINT
        ran = []
        with pytest.raises(KeyboardInterrupt):
            with protected():
                ran.append(True)
        assert not ran


def test_a_second_ctrl_c_raises_at_once():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with protected():
            _sigint()
            reached.append(interrupt.pending())
            _sigint()
            reached.append("after the second")
    assert reached == [signal.SIGINT]


def test_off_the_main_thread_nothing_changes():
    seen = []

    def work():
        with protected():
            seen.append(signal.getsignal(signal.SIGINT))

    before = signal.getsignal(signal.SIGINT)
    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert seen == [before]


def test_a_run_interrupted_mid_way_stops_between_chunks():
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as err:
            rockcd.run(output__progress=False)
    finally:
        timer.cancel()
    assert time.perf_counter() - t0 < 1.5   # the whole default case takes ~2 s with its sample: it stopped early
    assert err.traceback[-1].name == "checkpoint"   # raised at a safe point, not wherever the signal fell
    assert interrupt.pending() is None


def test_a_signal_inside_held_raises_when_the_block_ends():
    done = []
    with interrupt_guard():
        with pytest.raises(KeyboardInterrupt):
            with interrupt.held():
                _sigint()
                done.append("after the signal")   # outside protected a signal raised at once before
        assert done == ["after the signal"]
    with pytest.raises(KeyboardInterrupt):
        with protected():                          # inside protected it waits for the checkpoint, as before
            with interrupt.held():
                _sigint()
            done.append("protected")
    assert done == ["after the signal", "protected"]


def test_a_signal_between_a_temporary_file_and_its_cleanup_leaves_no_file(tmp_path, monkeypatch):
    # SIGTERM on a sweep landed after mkstemp made the index's temporary file and before the code
    # that removes it on an exception: a .index.csv.*.tmp was left in the results folder
    import tempfile

    from rockcd.core.files import atomic_write_text

    real = tempfile.mkstemp

    def mkstemp_then_signal(*a, **kw):
        out = real(*a, **kw)
        _sigint()
        return out

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp_then_signal)
    with interrupt_guard():
        with pytest.raises(KeyboardInterrupt):
            atomic_write_text(tmp_path / "index.csv", "a\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == []

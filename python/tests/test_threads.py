"""Solves release the GIL, and Ctrl-C (SIGINT) stops them between iterations."""
import os
import signal
import threading

import pytest

import shellspace as ss
from conftest import mesh


def long_solve(progress):
    """An interpolation with many Newton iterations (tens of progress lines)."""
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_rolled.obj")
    return ss.interpolate(A, B, F, 8, accuracy="reference", threads=1, progress=progress)


def test_another_thread_runs_while_a_solve_runs():
    started, seen = threading.Event(), threading.Event()

    def other():
        started.wait()
        seen.set()  # needs the GIL

    thread = threading.Thread(target=other)
    thread.start()
    during = []

    def progress(line):
        started.set()
        during.append(seen.is_set())

    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    _, report = ss.interpolate(A, B, F, 4, threads=1, progress=progress)
    thread.join()
    assert report["converged"] and len(during) >= 3
    # The other thread woke up while the solve was still running (between its iterations).
    assert any(during[1:])


def test_sigint_from_the_progress_callback_stops_at_once():
    calls = []

    def progress(line):
        calls.append(line)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        long_solve(progress)
    assert len(calls) == 2


def test_sigint_from_another_thread_stops_the_solve_promptly():
    calls = []
    running = threading.Event()

    def progress(line):
        calls.append(line)
        if len(calls) == 3:
            running.set()

    sent = []

    def interrupt():
        running.wait()
        sent.append(len(calls))
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=interrupt)
    thread.start()
    with pytest.raises(KeyboardInterrupt):
        long_solve(progress)
    thread.join()
    # It stopped at the first check after the signal: at most one more iteration ran.
    assert len(calls) <= sent[0] + 2


def test_an_exception_in_the_progress_callback_stops_the_solve():
    def progress(line):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        long_solve(progress)
    # The module is usable afterwards.
    A, F = mesh("collection/flat.obj")
    B, _ = mesh("collection/bent_x.obj")
    path, report = ss.interpolate(A, B, F, 2)
    assert report["converged"]


@pytest.mark.parametrize("operation", ["distances", "pga"])
def test_sigint_stops_the_worker_threads_of_a_collection_promptly(operation):
    """The workers cannot take the GIL; the waiting thread sees the signal and cancels."""
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_rolled.obj")
    shapes = [A, B, 0.5 * (A + B), A + 0.01, B - 0.01, 0.3 * A + 0.7 * B]
    lines = []
    running = threading.Event()

    def progress(line):
        lines.append(line)
        running.set()

    def interrupt():
        running.wait()
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=interrupt)
    thread.start()
    function = getattr(ss, operation)
    with pytest.raises(KeyboardInterrupt):
        if operation == "distances":
            function(shapes, F, steps=8, workers=2, accuracy="reference", progress=progress)
        else:
            function(shapes, F, steps=8, threads=2, accuracy="reference", progress=progress)
    thread.join()
    # Stopped well before the end: a distance matrix of 15 pairs, or a mean and 6 logarithms.
    assert len(lines) < 12

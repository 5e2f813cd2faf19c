"""Compiled kernels, and the one-off time a process spends loading them, booked apart from the work.

Every search hot loop of the package compiles through :func:`compiled_kernel`: numba in nopython mode with
its on-disk cache. Nothing imports numba at import time (importing it costs ~0.3 s: the command line starts
without it), and a kernel's machine code is loaded (from the cache, or compiled on a first run: seconds)
on its first call. Both are one-off costs that a query would otherwise be charged for, so both are booked
on this thread's :func:`one_off_seconds`: :meth:`~satplanner.planners.base.Planner.plan` reports what a
search paid there as ``load_time_s`` and the rest as ``wall_time_s``, and the agent's decision times
leave it out.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any


class _Ledger(threading.local):
    seconds = 0.0
    """A class attribute, so a thread that booked nothing reads 0 without an AttributeError (1-2 µs a read)."""


_ledger = _Ledger()
_jitted: dict[Callable[..., Any], Callable[..., Any]] = {}


def one_off_seconds() -> float:
    """Seconds this thread has spent importing numba and loading or compiling kernels (only ever grows)."""
    return _ledger.seconds


def _book(seconds: float) -> None:
    _ledger.seconds += seconds


def compiled_kernel(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` compiled by numba in nopython mode, cached on disk; numba is imported on the first call.

    Until its first call the kernel is a :class:`_FirstCall`, which loads the machine code for the call's
    argument types and books the time; from then on this returns numba's dispatcher itself.
    """
    kernel = _jitted.get(fn)
    if kernel is None:
        t0 = time.perf_counter()
        from numba import njit  # deferred, see the module docstring

        kernel = _jitted[fn] = _FirstCall(fn, njit(cache=True)(fn))
        _book(time.perf_counter() - t0)
    return kernel


class _FirstCall:
    """A kernel not yet called: its first call compiles (or loads from the cache) for the arguments' types,
    timed and booked, then runs it; the registry then holds the dispatcher, so later calls pay nothing here."""

    def __init__(self, fn: Callable[..., Any], dispatcher: Any) -> None:
        self.fn, self.dispatcher = fn, dispatcher

    def __call__(self, *args: Any) -> Any:
        if _jitted.get(self.fn) is self:
            from numba import typeof

            t0 = time.perf_counter()
            self.dispatcher.compile(tuple(typeof(a) for a in args))
            _book(time.perf_counter() - t0)
            _jitted[self.fn] = self.dispatcher
        return self.dispatcher(*args)

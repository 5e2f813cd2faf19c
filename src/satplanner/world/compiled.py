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


def compiled_entry(fn: Callable[..., Any], args: tuple[Any, ...]) -> Callable[..., Any]:
    """``fn``'s machine code for exactly the types of ``args``, called without numba's dispatch (loaded if need be).

    numba's dispatcher types every argument and looks the signature up on each call; the entry point of the
    compiled overload (what ``Dispatcher.compile`` returns in numba 0.60-0.68; not in its documented API, so any
    other return falls back to the dispatcher) only converts the arguments. On the graph search's 13 arguments
    a kernel with an empty body costs 0.42-0.44 µs a call through its entry and 0.83-0.91 µs through the
    dispatcher, and the 15-move query's kernel 2.0 µs against 2.5 µs (``satplanner experiment overhead``, load
    average 4-5). The entry checks no types: every later call must pass arguments of the types of ``args``, as
    the caller guarantees by keeping it beside the arrays it was chosen for. The loading is booked as
    :func:`compiled_kernel`'s is.
    """
    kernel: Any = compiled_kernel(fn)
    dispatcher = kernel.dispatcher if isinstance(kernel, _FirstCall) else kernel
    t0 = time.perf_counter()
    from numba import typeof

    entry: Callable[..., Any] = dispatcher.compile(tuple(typeof(a) for a in args))
    _book(time.perf_counter() - t0)
    if not callable(entry):  # a numba whose compile() returns nothing callable: dispatch as before
        entry = dispatcher
    _jitted[fn] = dispatcher
    return entry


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

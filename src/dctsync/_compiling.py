"""Whether the compiled engine is in numba's cache yet, and the line that tells a person it is not.

numba compiles the engine's kernels on their first call and keeps them in its cache
(``cache=True``: the ``__pycache__`` folders beside the sources, or ``NUMBA_CACHE_DIR``); later
processes load them in about a second. A cold cache (a new install, an edit of the engine) costs
minutes once. The commands that wait for it (shift, calibrate, sweep, size, reproduce) say so
before, and leave that time out of the rates and times they report.

Cold means: numba's cache index of one of the kernels a command calls first holds no entry for
the kernel's current source file (numba's own freshness rule: the index records the source's
modification time and size). Reading an index costs a millisecond and compiles nothing. An index
with entries for other argument types only looks warm: a warm-up that still runs after
:data:`SLOW_S` seconds says so then (:func:`warm_up`).
"""

from __future__ import annotations

import threading
import time

#: Minutes a cold cache costs each kind of first run (below), rounded up from the development machine
#: (2 shared cores; issue 22's compile-once changes: a shift 72-82 s quiet and 2.4 min while other work
#: ran, a sweep chunk 1.7 min under load; ``benchmarks/compile_profile.py``); a faster machine takes less.
COMPILE_MINUTES = {"batch": 2, "sizing": 3, "compiled": 2, "reference": 1}
#: A warm-up that takes longer than this compiles [s]: loading the engine from the cache takes 1-5 s
#: (imports included, on a busy machine), compiling one kernel's new argument types a minute.
SLOW_S = 20.0


def notice(kinds) -> str:
    """The line that says the engine compiles before a first run of ``kinds``, and for about how long."""
    minutes = sum(COMPILE_MINUTES[kind] for kind in set(kinds))
    return f"compiling the engine (once per install, about {minutes} min; later runs start at once)..."


#: What each command runs first: ``batch`` a sweep's chunk, ``sizing`` the sizing's batch runs (the same
#: kernels, other argument types), ``compiled`` and ``reference`` one ``simulate_shift`` on that engine.
KINDS = ("batch", "sizing", "compiled", "reference")


def _kernels(kind: str) -> list:
    """The numba dispatchers a first call of ``kind`` compiles; the engine's other kernels are their callees."""
    from dctsync import shift, thermal

    if kind in ("batch", "sizing"):
        from dctsync.sweep import batch

        # a sizing judges no thermal rows: their kernel stays cold until a sweep runs
        return [batch._free_wheels, batch._simulate_rows, shift._metrics_rows] + ([thermal._thermal_rows] if kind == "batch" else [])
    if kind == "compiled":
        from dctsync.engine import compiled

        return [compiled.simulate, shift._engagement_row]
    if kind == "reference":
        from dctsync.engine import model

        return [model.start, model.rhs, model.guards, model.transition, model.observe, shift._engagement_row]
    raise ValueError(f"kind = {kind!r}: must be one of {', '.join(KINDS)}")


def in_cache(dispatcher) -> bool | None:
    """Whether numba's cache holds a compiled entry of ``dispatcher`` for its current source; None if
    this numba does not say (then only a slow warm-up gives the notice, :func:`warm_up`)."""
    load = getattr(getattr(getattr(dispatcher, "_cache", None), "_cache_file", None), "_load_index", None)
    if load is None:
        return None
    try:
        return bool(load())
    except Exception:  # an unreadable index: numba recompiles too
        return False


def is_cold(*kinds: str) -> bool:
    """True when a first call of one of ``kinds`` would compile (a kernel has no current cache entry)."""
    return any(in_cache(kernel) is False for kind in kinds for kernel in _kernels(kind))


def _warm(kind: str) -> None:
    """One tiny run of ``kind``: compiles (or loads) what a first call would."""
    from dctsync.transmission import reference_transmission

    if kind == "batch":
        from dctsync.sweep.chunk import warm

        warm()
    elif kind == "sizing":
        from dctsync.design import evaluate

        evaluate(reference_transmission(), "4-3", 40.0, {"sleeve_force_n": [400.0]}, time_limit_s=1e-3)
    else:
        from dctsync.shift import simulate_shift

        simulate_shift(reference_transmission(), "4-3", 40.0, time_limit_s=1e-3, engine=kind, record=True)


def warm_up(kinds, say=None) -> float:
    """Compile (or load from the cache) the kernels of ``kinds`` now, with one tiny run of each.

    ``say(notice(kinds))`` comes first when the cache is cold (:func:`is_cold`), or after :data:`SLOW_S`
    seconds when a warm-looking cache still compiles: a kernel's index holds entries, but not the
    argument types this command calls it with (the sizing calls the batch kernel with other types
    than a sweep). Returns the seconds it took when it compiled, else 0.0 (loading takes about a
    second), for the caller to leave out of its own timing and to name.
    """
    kinds = tuple(kinds)
    cold = is_cold(*kinds)
    timer = None
    if cold and say is not None:
        say(notice(kinds))
    elif say is not None:
        timer = threading.Timer(SLOW_S, say, (notice(kinds),))
        timer.daemon = True
        timer.start()
    started = time.perf_counter()
    try:
        for kind in kinds:
            _warm(kind)
    finally:
        if timer is not None:
            timer.cancel()
    seconds = time.perf_counter() - started
    return seconds if cold or seconds > SLOW_S else 0.0


def compiled_note(seconds: float) -> str:
    """`` (after 212 s compiling the engine, once per install)`` for a closing line; "" when nothing compiled."""
    return f" (after {seconds:.0f} s compiling the engine, once per install)" if seconds > 0.0 else ""

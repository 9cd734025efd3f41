"""numba ufuncs built on their first call, not at import.

``numba.vectorize`` with explicit signatures compiles (or loads from numba's cache) when the module
is imported: for the drag models that cost ~2 s of every ``import dctsync.reflection``, paid by
commands that never evaluate a ufunc (the engine calls the scalar kernels). :func:`lazy_vectorize`
keeps the decorator's form and builds the same ufunc, with the same cache, on first use.
"""

from __future__ import annotations

import functools
import threading

import numba


class LazyUfunc:
    """A ``numba.vectorize`` ufunc of ``kernel`` over ``signatures``, built on the first call or attribute use."""

    def __init__(self, signatures, kernel, options: dict):
        self._signatures = signatures
        self._kernel = kernel
        self._options = options
        self._built = None
        self._lock = threading.Lock()
        functools.update_wrapper(self, getattr(kernel, "py_func", kernel))

    def ufunc(self):
        """The numpy ufunc (built once, thread-safe)."""
        if self._built is None:
            with self._lock:
                if self._built is None:
                    self._built = numba.vectorize(self._signatures, **self._options)(self._kernel)
        return self._built

    def __call__(self, *args, **kwargs):
        return self.ufunc()(*args, **kwargs)

    def __getattr__(self, name):  # nin, nout, reduce, ...: those of the ufunc
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.ufunc(), name)


def lazy_vectorize(signatures, cache: bool = True, **options):
    """``numba.vectorize(signatures, cache=cache, **options)``, built on first use (:class:`LazyUfunc`)."""
    def decorate(kernel) -> LazyUfunc:
        return LazyUfunc(signatures, kernel, dict(options, cache=cache))

    return decorate

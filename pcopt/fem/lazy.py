"""``njit`` that imports numba only when a kernel is first needed from numba itself.

A run whose kernels all come from the ahead-of-time compiled module (pcopt.fem.aot) never
imports numba (some 0.15-0.2 s of a fresh process). The first time numba is needed (a call
that the compiled module does not take, an attribute such as ``signatures``), :func:`ready`
imports it, makes every pending kernel's dispatcher (the same ``numba.njit(**options)`` as
before, so numba's on-disk cache is the same) and puts the dispatchers, and the numba objects
made by :func:`later`, in place of the stand-ins in every ``pcopt.fem`` module, so that numba
sees them when it compiles a kernel's callers. Kernels defined after that are plain dispatchers.
"""
from __future__ import annotations

import sys

_PENDING: list["Lazy"] = []
_LATER: list["Later"] = []
_READY = False


class Lazy:
    """Stands in for ``numba.njit(**options)(py_func)`` until numba is imported."""

    def __init__(self, py_func, options: dict):
        self.py_func, self.options, self.dispatcher = py_func, options, None
        self.__name__, self.__qualname__, self.__doc__ = py_func.__name__, py_func.__qualname__, py_func.__doc__
        self.__module__ = py_func.__module__
        _PENDING.append(self)

    def __call__(self, *args, **kwargs):
        ready()
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        ready()
        return getattr(self.dispatcher, name)

    def __repr__(self) -> str:
        return f"<lazy kernel {self.__module__}.{self.__qualname__}>"


class Later:
    """A numba object (e.g. an intrinsic) that ``make()`` builds once numba is imported."""

    def __init__(self, make):
        self.make, self.value = make, None
        _LATER.append(self)


def njit(*args, **options):
    """``@njit`` or ``@njit(**options)``, numba's own once numba is imported."""
    if _READY:
        import numba

        return numba.njit(*args, **options)
    if args and callable(args[0]):
        return Lazy(args[0], {})
    return lambda py_func: Lazy(py_func, options)


def later(make):
    """``make()`` now if numba is imported, else a stand-in that :func:`ready` replaces."""
    return make() if _READY else Later(make)


def real(obj):
    """The numba object behind a stand-in (``obj`` itself otherwise)."""
    if isinstance(obj, (Lazy, Later)):
        ready()
        return obj.dispatcher if isinstance(obj, Lazy) else obj.value
    return obj


def ready() -> None:
    """Import numba and put the real kernels in place of the stand-ins (once)."""
    global _READY
    if _READY:
        return
    import numba

    for item in _LATER:
        item.value = item.make()
    for kernel in _PENDING:
        kernel.dispatcher = numba.njit(**kernel.options)(kernel.py_func)
    _READY = True
    for name, module in list(sys.modules.items()):
        if name.startswith("pcopt.fem.") and module is not None:
            for attr, value in list(vars(module).items()):
                if isinstance(value, (Lazy, Later)):
                    setattr(module, attr, real(value))

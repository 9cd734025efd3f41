"""dctsync: drag torque at the synchronisers of a wet dual clutch transmission.

The few things most users need are here, and load on first use (``import dctsync`` stays light: it
imports neither numba nor the engine)::

    import dctsync

    dct = dctsync.reference_transmission()            # or dctsync.Transmission.from_toml("my_dct.toml")
    result = dctsync.simulate_shift(dct, "4-3", temperature_c=0.0)
    speed = dctsync.free_wheel_speed_rpm(dct, 3, 4, output_speed_rpm=1500.0, temperature_c=40.0)
    drag = dctsync.drag_at_synchroniser(dct, 3, 4, target_speed_rpm=speed, output_speed_rpm=1500.0,
                                        temperature_c=40.0)

Every public edge takes and gives speeds in rpm, torques in N m, forces in N, times in s and
temperatures in °C, the unit in each name (``output_speed_rpm``, ``total_nm``); SI stays inside the
model functions of :mod:`dctsync.drag` and the engine. Everything else is reachable in its module
(:mod:`dctsync.drag`, :mod:`dctsync.fluid`, :mod:`dctsync.cooling`, :mod:`dctsync.sweep`, ...; the API
reference lists them) but not advertised here.
"""

from __future__ import annotations

import importlib

from dctsync._version import __version__

#: Each public name and the module that defines it (imported when the name is first used).
_PUBLIC = {
    "Transmission": "dctsync.transmission",
    "reference_transmission": "dctsync.transmission",
    "simulate_shift": "dctsync.shift",
    "ShiftResult": "dctsync.shift",
    "drag_at_synchroniser": "dctsync.reflection",
    "free_wheel_speed_rpm": "dctsync.reflection",
    "DragBreakdown": "dctsync.reflection",
    "idle_drag": "dctsync.cooling",
    "load_study": "dctsync.sweep",
    "run_study": "dctsync.sweep",
    "load_results": "dctsync.sweep",
    "size": "dctsync.design",
    "evaluate": "dctsync.design",
}
#: Public names whose definition carries another name in its module.
_DEFINED_AS = {"run_study": "run"}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'dctsync' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), _DEFINED_AS.get(name, name))
    globals()[name] = value  # later uses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))

"""Every drag source of the DCT reflected to the synchroniser of the target gear (spec §2).

During a shift one clutch is engaged: the engine (clutch drum) turns at
``omega_engine = ratio_engaged * omega_output_engaged``. The target gear's idler, its pinion, the
open input shaft, the other pinions and idlers on that shaft and the open clutch's friction plates
turn together: one rigid body, the *target side*, whose speed ``omega`` (of the target idler) is
free. Each part ``p`` turns at ``k_p * omega + c_p``: ``k_p`` is its speed ratio to the target idler
when it belongs to the target side (1 for the idler, the gear ratio for the open shaft...) and
``c_p`` its speed when it does not (engine, output shafts, housing).

Every drag source is an *element* between two parts A and B (a bearing, the clutch pack, the oil
annulus, a cone film; windage and tooth friction act between a part and the housing). Its torque
``T(delta)``, ``delta = omega_A - omega_B``, has the sign of ``delta`` and acts as ``-T`` on A and
``+T`` on B. By power balance its torque at the target idler is ``-T(delta) (k_A - k_B)``: for a
source on a part turning ``k`` times as fast as the idler, the source torque times ``k``.

Sign convention: a positive reflected torque accelerates the target gear.

Modes (the paper's): *relative* elements are driven by the slip between the engine side and the
open shaft (open clutch, concentric-shaft annulus, inter-shaft bearings); *absolute* elements by
the target side's own speed against the housing or the output shafts (windage, tooth friction,
support bearings, idler needle bearings, unloaded cone films).

The numerical core is a set of ``numba`` kernels over a flat element table, shared by the Python
API here and the compiled engine, so both evaluate the same physics.

This module is the public drag API (:func:`drag_at_synchroniser`, :func:`breakdown`); the rooms behind it,
whose names it re-exports:

* :mod:`dctsync.drag_model`: the parts' kinematics and the element table of one case (:func:`build_drag_model`);
* :mod:`dctsync.drag_table`: the element rows, the folded drag table and the compiled :func:`net_drag`;
* :mod:`dctsync.kinks`: where the net drag has kinks;
* :mod:`dctsync.clutch_film`: the open clutch's film in time over a table;
* :mod:`dctsync.free_wheel`: the free-wheeling speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dctsync import _validation as check
from dctsync._deprecation import renamed_attribute
from dctsync.clutch_film import (  # noqa: F401
    corrected_clutch_row,
    film_rate,
    film_term_row,
    full_film,
    steady_film,
)
from dctsync.drag_model import (  # noqa: F401
    ABSOLUTE_COMPONENTS,
    COMPONENT_LABELS,
    COMPONENTS,
    RELATIVE_COMPONENTS,
    RPM,
    SLEEVE_SPEED_RANGE_RPM,
    ShiftDragModel,
    _build_drag_model,
    build_drag_model,
    check_sleeve_speed_rpm,
    equilibrium_brackets,
    part_kinematics,
)
from dctsync.drag_table import (  # noqa: F401
    _CODE,
    _COEFFICIENTS,
    _DK,
    _FILM,
    _IDLER,
    _S_BOUND,
    _S_BOUND_IDLER,
    _S_BOUND_TOTAL,
    _S_CLUTCH_ROW,
    _S_COUNT,
    _S_EVALUATIONS,
    _S_FILM_ROW,
    _S_FIRST,
    _S_HIGH,
    _S_LOW,
    _S_MESH_ROW,
    ANNULUS,
    BEARING,
    BEARING_RAMP_SPEED,
    BEARING_TERM,
    CLUTCH,
    CLUTCH_TERM,
    CONE_FILM,
    LINEAR_TERM,
    MESH,
    MESH_TERM,
    SURROGATE_DEGREE,
    SURROGATE_FIRST_COEFFICIENT,
    SURROGATE_PANEL,
    SURROGATE_TERM,
    TABLE_COLUMNS,
    WINDAGE,
    WINDAGE_TERM,
    _breakdown_over_speeds,
    _element_torque,
    fold_drag_tables,
    net_drag,
    net_drag_call,
    reflected_element_torques,
)
from dctsync.free_wheel import (  # noqa: F401
    NoEquilibriumError,
    free_wheel_root,
    free_wheel_speed,
    free_wheel_speed_rpm,
    solve_free_wheel,
    stable_free_wheel,
)
from dctsync.kinks import (  # noqa: F401
    KINKS_PER_TERM,
    _clutch_regime_at,
    closed_form_kinks,
)
from dctsync.transmission import Transmission

# ----------------------------------------------------------------------------- public API

#: Target idler speeds the drag is evaluated at [rpm], as a shift's start speed.
TARGET_SPEED_RANGE_RPM = (-20000.0, 20000.0)
#: Largest |cone torque| on the idler [N m]: 20000 N on four 250 mm cones at 3 deg with friction 0.5 gives
#: about 95 000 N m; above it no synchroniser of the transmission file's ranges can carry the torque.
CONE_TORQUE_LIMIT_NM = 1e5


@dataclass(frozen=True)
class DragBreakdown:
    """Reflected drag at the target idler [N m], positive accelerating it.

    ``total_nm`` is the net drag; ``components_nm`` maps each name of :data:`COMPONENTS` to its torque;
    ``modes_nm`` maps ``"absolute"`` and ``"relative"`` to theirs; ``elements_nm`` maps every individual
    source (each gear's windage, each bearing...) to its torque. Values are floats for scalar speeds, else
    arrays. Speeds are in rpm, like every public speed (the unit in the name). The names before 0.2
    (``total``, ``components``, ``modes``, ``elements``) still read, with a ``DeprecationWarning``.
    """

    target_speed_rpm: float | np.ndarray  # target idler speed [rpm]
    total_nm: float | np.ndarray
    components_nm: dict
    modes_nm: dict
    elements_nm: dict
    clutch_slip_rpm: float | np.ndarray  # engine minus open-shaft speed [rpm]

    total = renamed_attribute("total", "total_nm", "DragBreakdown")
    components = renamed_attribute("components", "components_nm", "DragBreakdown")
    modes = renamed_attribute("modes", "modes_nm", "DragBreakdown")
    elements = renamed_attribute("elements", "elements_nm", "DragBreakdown")

    def to_frame(self):
        """The breakdown as a pandas DataFrame, one row per speed (rpm and N m columns; ``attrs["units"]``)."""
        import pandas as pd

        from dctsync._units import with_units

        data = {"target_speed_rpm": np.atleast_1d(self.target_speed_rpm),
                "clutch_slip_rpm": np.atleast_1d(self.clutch_slip_rpm)}
        data.update({f"{name}_nm": np.atleast_1d(value) for name, value in self.components_nm.items()})
        data.update({f"{name}_nm": np.atleast_1d(value) for name, value in self.modes_nm.items()})
        data["total_nm"] = np.atleast_1d(self.total_nm)
        return with_units(pd.DataFrame(data))


def breakdown(model: ShiftDragModel, target_speed, cone_torque=0.0, target_cone_film=True, film=np.nan) -> DragBreakdown:
    """Evaluate a built model at target idler speeds [rad/s]; see :func:`drag_at_synchroniser` (speeds out in rpm).

    ``film`` is the open clutch's film state r_f^2 [m^2] at each speed (NaN: the steady film), as the engine
    integrates it.
    """
    speeds = check.finite("target_speed", target_speed)
    cone = check.finite("cone_torque", cone_torque)
    films = np.asarray(film, dtype=float)
    speeds_b, cone_b, films_b = np.broadcast_arrays(np.atleast_1d(speeds).ravel(), np.atleast_1d(cone).ravel(),
                                                    np.atleast_1d(films).ravel())
    per_element = _breakdown_over_speeds(np.ascontiguousarray(speeds_b, dtype=float), np.ascontiguousarray(cone_b, dtype=float),
                                         bool(target_cone_film), np.ascontiguousarray(films_b, dtype=float), *model.arrays)
    # Row by row (not a matrix product, whose BLAS summation order depends on the number of
    # speeds) so that a speed gives the same numbers alone or in an array.
    members = model.component_matrix().astype(bool)
    by_component = np.stack([per_element[:, row].sum(axis=1) for row in members], axis=1)
    shape = np.broadcast(speeds, cone, films).shape
    scalar = shape == ()

    def shaped(values):
        values = np.asarray(values).reshape(shape) if not scalar else float(np.asarray(values).ravel()[0])
        return values

    components = {name: shaped(by_component[:, i]) for i, name in enumerate(COMPONENTS)}
    relative = sum(by_component[:, COMPONENTS.index(name)] for name in RELATIVE_COMPONENTS)
    absolute = sum(by_component[:, COMPONENTS.index(name)] for name in ABSOLUTE_COMPONENTS)
    target = speeds_b
    slip = model.engine_speed - target * model.target_ratio
    return DragBreakdown(
        target_speed_rpm=shaped(target / RPM), total_nm=shaped(per_element.sum(axis=1)), components_nm=components,
        modes_nm={"absolute": shaped(absolute), "relative": shaped(relative)},
        elements_nm={name: shaped(per_element[:, e]) for e, name in enumerate(model.names)},
        clutch_slip_rpm=shaped(slip / RPM),
    )


def drag_at_synchroniser(transmission: Transmission, target_gear: int, engaged_gear: int, *, target_speed_rpm,
                         output_speed_rpm: float, temperature_c: float, cone_torque_nm=0.0,
                         target_cone_film: bool = True, components=None) -> DragBreakdown:
    """Total drag reflected to the target gear's idler and its breakdown by component and mode.

    The public entry takes rpm like every other (keyword-only, the unit in the name); the rad/s
    path inside is :func:`build_drag_model` and :func:`breakdown`.

    Parameters
    ----------
    transmission : Transmission
    target_gear : int
        Gear being synchronised (its idler is the reference part).
    engaged_gear : int
        Gear whose clutch is engaged; must be on the other input shaft.
    target_speed_rpm : array_like
        Speed of the target idler [rpm].
    output_speed_rpm : float
        Speed of the target gear's output shaft, i.e. of the sleeve [rpm].
    temperature_c : float
        Oil temperature [°C].
    cone_torque_nm : array_like
        Synchroniser cone torque on the idler [N m]; it loads the target mesh (tooth friction).
    target_cone_film : bool
        Whether the target synchroniser's own cones are unloaded, so that their film shear drags.
    components : iterable of str, optional
        Restrict to these components of :data:`COMPONENTS`.

    Returns
    -------
    DragBreakdown
        Positive torques accelerate the target gear; its speeds are in rpm (``target_speed_rpm``,
        ``clutch_slip_rpm``), as in ``to_frame``.
    """
    target_speed = check.in_range("target_speed_rpm", target_speed_rpm, *TARGET_SPEED_RANGE_RPM, "rpm") * RPM
    output_speed = check_sleeve_speed_rpm(output_speed_rpm) * RPM
    temperature_c = transmission.check_temperature(temperature_c, one=True)
    cone = check.in_range("cone_torque_nm", cone_torque_nm, -CONE_TORQUE_LIMIT_NM, CONE_TORQUE_LIMIT_NM, "N m")
    model = _build_drag_model(transmission, target_gear, engaged_gear, output_speed, temperature_c, components)
    return breakdown(model, target_speed, cone, check.flag("target_cone_film", target_cone_film))



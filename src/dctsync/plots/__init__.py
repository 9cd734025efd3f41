"""Figures for engineers: labelled axes with units, legends, readable at A4 width.

Each drag component keeps one colour across every figure (:data:`COMPONENT_COLOURS`). The figures are
grouped by what they show, one module each:

* :mod:`.style`: the page width, the colours and :func:`save`;
* :mod:`.legends`: legends that cover no data (:func:`place_legend`, :func:`covered_data`);
* :mod:`.drag`: drag against speed (``dctsync drag``, ``dctsync components``);
* :mod:`.engagement`: one engagement over time (``dctsync shift``, the paper's Figs 8-11 and 13);
* :mod:`.reproduction`: the paper's study across shifts and temperatures (Figs 3-7, 12, robustness);
* :mod:`.sizing`: a sizing's feasible region (``dctsync size``);
* :mod:`.fit`: a fit's data against its model, with residuals (``dctsync fit``).

Every figure function and constant is offered here too, as ``dctsync.plots.<name>``.
"""

import matplotlib

matplotlib.use("Agg")  # before any pyplot import: no display needed

from dctsync.plots.drag import (  # noqa: E402, F401
    component_datasheet,
    drag_against_speed,
    spans_decades,
    speed_grid,
    stacked_drag,
)
from dctsync.plots.engagement import (  # noqa: E402, F401
    engagement_drag_figure,
    engagement_figure,
    engagement_speeds_figure,
    force_time_panel,
    force_travel_panel,
    shift_force_figure,
    speeds_panel,
)
from dctsync.plots.fit import fit_figure  # noqa: E402, F401
from dctsync.plots.legends import (  # noqa: E402, F401
    INSIDE_LOCATIONS,
    covered_data,
    covers_artist,
    data_artists,
    place_legend,
)
from dctsync.plots.reproduction import (  # noqa: E402, F401
    LINING_COLOURS,
    LINING_STYLES,
    TEMPERATURE_COLOURS,
    TORNADO_COLOURS,
    TORNADO_FACTORS,
    assumed_against_simulated_drag,
    classical_against_simulated,
    drag_over_engagements,
    linings_figure,
    shift_colours,
    temperature_figure,
    tornado_figure,
)
from dctsync.plots.sizing import (  # noqa: E402, F401
    REGION_COLOURS,
    REGION_NAMES,
    sizing_region,
)
from dctsync.plots.style import (  # noqa: E402, F401
    A4_WIDTH_IN,
    COMPONENT_COLOURS,
    PHASE_COLOURS,
    save,
)

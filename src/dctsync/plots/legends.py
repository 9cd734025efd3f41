"""Legends that cover no data: where a legend may stand, checked on the drawn figure.

:func:`place_legend` tries the axes' corners and edges (:data:`INSIDE_LOCATIONS`), then beside the
axes; :func:`covered_data` says which plotted data a legend hides, in display coordinates, against
every axes of the figure (the tests' figure checks use it too).
"""

from __future__ import annotations

import numpy as np

#: Where :func:`place_legend` tries a legend, in order: the axes' corners and edges, then beside it.
INSIDE_LOCATIONS = ("upper right", "upper left", "lower right", "lower left", "center right", "center left",
                    "upper center", "lower center")


def data_artists(figure):
    """``(axes, artist)`` of every plotted datum: lines, filled areas, bars, markers and images drawn
    in data coordinates. Reference lines (``axhline``, ``axvline``) and phase shading are in axes
    coordinates along one direction and do not count."""
    from matplotlib.collections import Collection
    from matplotlib.image import AxesImage
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    for ax in figure.axes:
        if not ax.get_visible():
            continue
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.images):
            # a patch's own transform includes its shape's; its data transform is the one to compare
            transform = artist.get_data_transform() if isinstance(artist, Patch) else artist.get_transform()
            if isinstance(artist, Collection) and len(artist.get_offsets()):
                transform = artist.get_offset_transform()  # scatter markers: placed in data, drawn in points
            if artist.get_visible() and isinstance(artist, (Line2D, Collection, Patch, AxesImage)) \
                    and transform == ax.transData:
                yield ax, artist


def _segments_cross(points, box) -> bool:
    """Any segment between consecutive finite display points meets the box (Liang–Barsky)."""
    start, end = points[:-1], points[1:]
    keep = np.isfinite(start).all(axis=1) & np.isfinite(end).all(axis=1)
    start, end = start[keep], end[keep]
    if not len(start):
        return False
    delta = end - start
    low, high = np.zeros(len(start)), np.ones(len(start))
    for axis, (lower, upper) in enumerate(((box.x0, box.x1), (box.y0, box.y1))):
        for p, q in ((-delta[:, axis], start[:, axis] - lower), (delta[:, axis], upper - start[:, axis])):
            parallel = p == 0
            low = np.where(parallel & (q < 0), 2.0, low)  # parallel and outside: never inside
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = q / p
            low = np.where(~parallel & (p < 0), np.maximum(low, ratio), low)
            high = np.where(~parallel & (p > 0), np.minimum(high, ratio), high)
    return bool(np.any(low <= high))


def _inside(points, box) -> bool:
    finite = points[np.isfinite(points).all(axis=1)]
    return bool(np.any((finite[:, 0] >= box.x0) & (finite[:, 0] <= box.x1) & (finite[:, 1] >= box.y0) & (finite[:, 1] <= box.y1)))


def covers_artist(box, ax, artist) -> bool:
    """Whether the display box ``box`` hides part of ``artist`` as far as it shows inside ``ax``."""
    from matplotlib.collections import PathCollection
    from matplotlib.lines import Line2D
    from matplotlib.path import Path
    from matplotlib.transforms import Bbox

    visible = Bbox.intersection(box, ax.bbox)
    if visible is None or visible.width <= 0 or visible.height <= 0:
        return False
    transform = artist.get_transform()
    if isinstance(artist, PathCollection) and len(artist.get_offsets()):  # scatter markers
        points = artist.get_offset_transform().transform(np.asarray(artist.get_offsets(), dtype=float))
        pad = np.sqrt(np.max(artist.get_sizes(), initial=36.0)) * ax.figure.dpi / 72.0 / 2.0
        return _inside(points, Bbox.from_extents(visible.x0 - pad, visible.y0 - pad, visible.x1 + pad, visible.y1 + pad))
    if isinstance(artist, Line2D):
        points = transform.transform(np.asarray(artist.get_xydata(), dtype=float))
        marker = artist.get_marker() not in (None, "", " ", "None", "none")
        if marker:
            pad = artist.get_markersize() * ax.figure.dpi / 72.0 / 2.0
            if _inside(points, Bbox.from_extents(visible.x0 - pad, visible.y0 - pad, visible.x1 + pad, visible.y1 + pad)):
                return True
        drawn = artist.get_linestyle() not in ("None", "none", "", " ")
        return drawn and (_inside(points, visible) or _segments_cross(points, visible))
    if hasattr(artist, "get_paths"):
        paths = [transform.transform_path(path) for path in artist.get_paths()]
        filled = len(np.atleast_1d(artist.get_facecolor())) > 0
    elif hasattr(artist, "get_path"):
        paths = [transform.transform_path(artist.get_path())]  # a patch's transform includes its shape's
        filled = artist.get_fill()
    else:  # an image
        extent = artist.get_window_extent()
        return Bbox.intersection(extent, visible) is not None
    corners = np.array([[visible.x0, visible.y0], [visible.x1, visible.y0], [visible.x1, visible.y1], [visible.x0, visible.y1]])
    for path in paths:
        vertices = path.vertices
        if _inside(vertices, visible) or _segments_cross(np.vstack([vertices, vertices[:1]]), visible):
            return True
        if filled and Path(vertices).contains_points(corners).any():
            return True
    return False


def covered_data(figure, legend, draw=True) -> list[str]:
    """Labels (or types) of the plotted data that ``legend`` hides; empty when it hides none.

    Checked in display coordinates after a draw (``draw=False``: the figure was drawn since its
    last change), against every axes of ``figure``: a legend beside one panel can cover the next.
    """
    if draw:
        figure.canvas.draw()
    box = legend.get_window_extent(figure.canvas.get_renderer())
    return [artist.get_label() or type(artist).__name__ for ax, artist in data_artists(figure)
            if covers_artist(box, ax, artist)]


def place_legend(ax, handles=None, labels=None, outside=None, draw=True, **options):
    """A legend of ``ax`` that covers no plotted data of its figure.

    The first free place of :data:`INSIDE_LOCATIONS`, else beside the axes: right of it and of a
    twin axis's labels, or ``outside = (loc, bbox_to_anchor)`` in axes fractions. Call it once the
    figure's layout is final (after ``tight_layout``): the check is made on the drawn figure
    (``draw=False``: drawn already, for the second legend of a figure; a legend moves no data).
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    figure = ax.figure
    if draw:
        figure.canvas.draw()  # final limits and positions
    for loc in INSIDE_LOCATIONS:
        legend = ax.legend(handles, labels, loc=loc, **options)
        if not covered_data(figure, legend, draw=False):
            return legend
    if outside is None:
        renderer = figure.canvas.get_renderer()
        twins = [other for other in figure.axes if other is not ax and other.bbox.bounds == ax.bbox.bounds]
        right = max([ax.bbox.x1] + [twin.get_tightbbox(renderer).x1 for twin in twins])
        outside = ("upper left", ((right - ax.bbox.x0) / ax.bbox.width + 0.02, 1.0))
    return ax.legend(handles, labels, loc=outside[0], bbox_to_anchor=outside[1], **options)

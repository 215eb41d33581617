"""The path guide's data (:mod:`.table`): a spatial grid of piecewise-constant directional distributions,
plain numpy, used by the ``guidedpath`` integrator (:mod:`exporters.mitsuba.guided`)."""

from .table import FACETS, GuideTable, facet_normals

__all__ = ["FACETS", "GuideTable", "facet_normals"]

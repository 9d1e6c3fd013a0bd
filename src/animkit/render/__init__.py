"""Pictures of animation: curve plots as a graph editor draws them."""

from __future__ import annotations

from animkit.render.plots import CurvePanel, PlottedCurve, handles, save_curve_plot

__all__ = ["CurvePanel", "PlottedCurve", "handles", "save_curve_plot"]

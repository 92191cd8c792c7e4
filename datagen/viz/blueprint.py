"""Blueprints: how the viewer lays out the views of each recording.

Contract: each function returns an ``rerun.blueprint.Blueprint`` (or a ``Tab``) whose views
point at the entity roots the logging modules write: ``human/``, ``elephant/``,
``sweep/<model>/``, ``surrogate/<name>/`` and ``diagnosis/<model>/``. ``demo_blueprint``
puts them in tabs, one tab per stage of the demo; ``tabs_for_entities(paths)`` builds the
tabs that a recording's entities call for, which is how ``snapshot`` finds a file's tabs.
Blueprints only arrange views; they carry no data.

Each view shows one unit on its y axis (force and displacement get separate panels), and
every ``Tab`` names the timeline its views plot against (``t``, time since the step's onset,
for the trunks and the diagnoses; ``epoch`` for the surrogates' loss curves), which the
blueprint selects in the time panel.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import rerun.blueprint as rrb

from trunklab.datagen.viz.plot2d import PLOT_BOUNDS
from trunklab.datagen.viz.series import TIME_TIMELINE


@dataclass(frozen=True)
class Tab:
    name: str
    container: rrb.Container
    timeline: str = TIME_TIMELINE


def _time_series(origin: str, name: str, contents: str = "$origin/**") -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, contents=contents, name=name,
                              plot_legend=rrb.PlotLegend(corner="RightBottom"))


def diagnosis_tab(model: str) -> Tab:
    root = f"diagnosis/{model}"
    name = f"diagnosis: {model}"
    # The signals across the top; the small x-y plots in a row below, where they get room.
    container = rrb.Vertical(
        _time_series(f"{root}/signals", f"{model}: measured (points) vs model (lines)"),
        rrb.Horizontal(
            rrb.Spatial2DView(origin=f"{root}/error_plot", name="error, step by step",
                              visual_bounds=rrb.VisualBounds2D(**PLOT_BOUNDS)),
            rrb.Spatial2DView(origin=f"{root}/residual_plot", name="residual by segment",
                              visual_bounds=rrb.VisualBounds2D(**PLOT_BOUNDS)),
            rrb.TextDocumentView(origin=f"{root}/summary", name="summary"),
        ),
        row_shares=[3, 2],
        name=name,
    )
    return Tab(name, container)


def human_tab() -> Tab:
    container = rrb.Horizontal(
        rrb.Spatial3DView(origin="human/trunk", name="human trunk (FE)"),
        rrb.Vertical(
            _time_series("human/signals", "force at T8 (N)", "$origin/force_N"),
            _time_series("human/signals", "T8 displacement (mm)", "$origin/t8_displacement_mm"),
        ),
        name="human trunk",
    )
    return Tab("human trunk", container)


def elephant_tab() -> Tab:
    container = rrb.Horizontal(
        rrb.Spatial3DView(origin="elephant/trunk", name="elephant trunk (rods by active tension)"),
        _time_series("elephant/signals", "tip position (m)"),
        name="elephant trunk",
    )
    return Tab("elephant trunk", container)


def sweep_tab(models: tuple[str, ...]) -> Tab:
    columns = [
        rrb.Spatial2DView(origin=f"sweep/{model}/outputs", name=f"{model}: outputs against swept parameters")
        for model in models
    ]
    return Tab("sweeps", rrb.Horizontal(*columns, name="sweeps"))


def surrogate_tab(names: tuple[str, ...]) -> Tab:
    columns = [
        rrb.Vertical(
            _time_series(f"surrogate/{name}/loss", f"{name}: loss by epoch"),
            rrb.Spatial2DView(origin=f"surrogate/{name}/vs_physics_plots",
                              name=f"{name}: surrogate against physics (held out)"),
            row_shares=[1, 2],
        )
        for name in names
    ]
    return Tab("surrogates", rrb.Horizontal(*columns, name="surrogates"), timeline="epoch")


def tabs_blueprint(tabs: list[Tab], active: int = 0, *, collapse_panels: bool = False) -> rrb.Blueprint:
    """The tabs in one blueprint, ``active`` shown, its timeline selected."""
    return rrb.Blueprint(
        rrb.Tabs(*(tab.container for tab in tabs), active_tab=active),
        rrb.TimePanel(timeline=tabs[active].timeline, state="collapsed" if collapse_panels else None),
        collapse_panels=collapse_panels,
    )


def _children(paths: Iterable[str], prefix: str, needs: str = "") -> tuple[str, ...]:
    """The entity-path parts right under ``prefix`` (in order of first appearance)."""
    found = {}
    for path in paths:
        parts = path.strip("/").split("/")
        if len(parts) > 2 and parts[0] == prefix and (not needs or parts[2] == needs):
            found.setdefault(parts[1], None)
    return tuple(found)


def tabs_for_entities(paths: Iterable[str]) -> list[Tab]:
    """The tabs a recording with these entity paths calls for, in the demo's order."""
    paths = list(paths)
    tabs = []
    if any(p.strip("/").startswith("human/trunk") for p in paths):
        tabs.append(human_tab())
    if any(p.strip("/").startswith("elephant/trunk") for p in paths):
        tabs.append(elephant_tab())
    if sweeps := _children(paths, "sweep", needs="outputs"):
        tabs.append(sweep_tab(sweeps))
    if surrogates := _children(paths, "surrogate"):
        tabs.append(surrogate_tab(surrogates))
    tabs.extend(diagnosis_tab(model) for model in _children(paths, "diagnosis", needs="signals"))
    return tabs


def diagnosis_blueprint(model: str) -> rrb.Blueprint:
    return tabs_blueprint([diagnosis_tab(model)])


def sweep_blueprint(models: tuple[str, ...] = ("human", "elephant")) -> rrb.Blueprint:
    return tabs_blueprint([sweep_tab(models), human_tab(), elephant_tab()])


def surrogate_blueprint(names: tuple[str, ...]) -> rrb.Blueprint:
    return tabs_blueprint([surrogate_tab(names)])


def demo_blueprint(
    models: tuple[str, ...] = ("human", "elephant"),
    surrogates: tuple[str, ...] = ("human-forward", "elephant-forward"),
) -> rrb.Blueprint:
    """Every stage of ``trunklab demo``, one tab each; the human trunk first, on ``t``."""
    return tabs_blueprint([human_tab(), elephant_tab(), sweep_tab(models), surrogate_tab(surrogates),
                           *(diagnosis_tab(model) for model in models)])

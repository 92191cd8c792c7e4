"""Blueprints: how the viewer lays out the views of each recording.

Contract: each function returns an ``rerun.blueprint.Blueprint`` whose views point at the
entity roots the logging modules write: ``human/``, ``elephant/``, ``sweep/<model>/``,
``surrogate/<name>/`` and ``diagnosis/<model>/``. ``demo_blueprint`` puts them in tabs, one
tab per stage of the demo. Blueprints only arrange views; they carry no data.
"""

from __future__ import annotations

import rerun.blueprint as rrb


def _diagnosis_tab(model: str) -> rrb.Container:
    root = f"diagnosis/{model}"
    return rrb.Horizontal(
        rrb.TimeSeriesView(origin=f"{root}/signals", name=f"{model}: measured vs model"),
        rrb.Vertical(
            rrb.BarChartView(origin=f"{root}/residual_by_segment", name="residual by segment"),
            rrb.TextDocumentView(origin=f"{root}/summary", name="summary"),
        ),
        column_shares=[2, 1],
        name=f"diagnosis: {model}",
    )


def diagnosis_blueprint(model: str) -> rrb.Blueprint:
    return rrb.Blueprint(_diagnosis_tab(model), collapse_panels=False)


def _human_tab() -> rrb.Container:
    return rrb.Horizontal(
        rrb.Spatial3DView(origin="human/trunk", name="human trunk (FE)"),
        rrb.TimeSeriesView(origin="human/signals", name="T8 signals"),
        name="human trunk",
    )


def _elephant_tab() -> rrb.Container:
    return rrb.Horizontal(
        rrb.Spatial3DView(origin="elephant/trunk", name="elephant trunk (rods by force)"),
        rrb.TimeSeriesView(origin="elephant/signals", name="tip signals"),
        name="elephant trunk",
    )


def _sweep_tab(models: tuple[str, ...]) -> rrb.Container:
    columns = [
        rrb.Vertical(
            rrb.Spatial2DView(origin=f"sweep/{model}/scatter", name=f"{model}: parameter scatter"),
            rrb.TimeSeriesView(origin=f"sweep/{model}/properties", name=f"{model}: properties by sample_id"),
        )
        for model in models
    ]
    return rrb.Horizontal(*columns, name="sweeps")


def _surrogate_tab(names: tuple[str, ...]) -> rrb.Container:
    columns = [
        rrb.Vertical(
            rrb.TimeSeriesView(origin=f"surrogate/{name}/loss", name=f"{name}: loss"),
            rrb.Spatial2DView(origin=f"surrogate/{name}/vs_physics", name=f"{name}: surrogate vs physics"),
        )
        for name in names
    ]
    return rrb.Horizontal(*columns, name="surrogates")


def sweep_blueprint(models: tuple[str, ...] = ("human", "elephant")) -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Tabs(_sweep_tab(models), _human_tab(), _elephant_tab()))


def surrogate_blueprint(names: tuple[str, ...]) -> rrb.Blueprint:
    return rrb.Blueprint(_surrogate_tab(names))


def demo_blueprint(
    models: tuple[str, ...] = ("human", "elephant"),
    surrogates: tuple[str, ...] = ("human-forward", "elephant-forward"),
) -> rrb.Blueprint:
    """Every stage of ``trunklab demo``, one tab each."""
    return rrb.Blueprint(
        rrb.Tabs(
            _human_tab(),
            _elephant_tab(),
            _sweep_tab(models),
            _surrogate_tab(surrogates),
            *(_diagnosis_tab(model) for model in models),
        ),
        collapse_panels=False,
    )

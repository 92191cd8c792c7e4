"""The ablation options of the synthetic trials and the reproduction do what they say.

Not the ablation's numbers (those are measured by ``python -m trunklab.bench.elephant_ablation``):
only that the linear-profile programme progresses linearly in time as Eqs. 15-16 do, that the
reach scales change what they name and nothing else, and that the progress-deviation figure is
right on closed forms.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from trunklab.bench.elephant_ablation import main as ablation_main
from trunklab.datagen.elephant import ElephantTrunk
from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.reaching import minimum_jerk
from trunklab.datagen.elephant.reproduce import _tip_progress_deviation, reproduce
from trunklab.datagen.elephant.synergy import synergy_programme
from trunklab.datagen.elephant.synthetic import draw_synergy, generate_reaching_trials, linear_programme
from trunklab.datagen.errors import InputError


@pytest.fixture(scope="module")
def trunk():
    return ElephantTrunk()


@pytest.mark.parametrize("intended", ["B", "BE"])
def test_linear_programme_progresses_as_eqs_15_16(trunk, intended):
    synergy = draw_synergy(np.random.default_rng(4), intended)
    duration = 1.7
    lin = linear_programme(synergy, trunk, duration)
    n = int(round(duration * CONTROL_HZ))
    assert lin.shape == (n, 9, 3)
    held = synergy_programme(synergy, trunk, duration, n_ctrl=3 * n)  # its end: the target
    start, target = held[0], held[-1]
    np.testing.assert_allclose(lin[0], start, rtol=0, atol=1e-12)
    # Eq. 15's weight t_j / T at t_j = j / f_s: the fraction of the way to the target.
    weight = np.arange(n) / n
    for var in (0, 2):  # dF_L and F_R are affine in the blend
        span = target[:, var] - start[:, var]
        moving = np.abs(span) > 1e-9 * np.abs(target[:, var]).max()
        frac = (lin[:, moving, var] - start[moving, var]) / span[moving]
        np.testing.assert_allclose(frac, np.repeat(weight[:, None], moving.sum(), 1), atol=1e-12)
    # The ventral rod never pushes: F_mL >= dF_L / 2 at every sample.
    assert np.all(lin[..., 1] >= 0.5 * lin[..., 0] - 1e-12)


def test_minimum_jerk_programme_is_not_linear(trunk):
    """The default trial's blend is minimum jerk over 80 % of T: far from t/T mid-reach."""
    synergy = draw_synergy(np.random.default_rng(4), "B")
    prog = synergy_programme(synergy, trunk, 2.0)
    seg = int(np.argmax(prog[-1, :, 0]))
    frac = prog[:, seg, 0] / prog[-1, seg, 0]
    t_over_T = np.arange(prog.shape[0]) / prog.shape[0]
    assert np.max(np.abs(frac - t_over_T)) > 0.15


def test_progress_deviation_on_closed_forms():
    tau = np.linspace(0.0, 1.0, 2001)
    chord = np.array([0.3, -0.4])
    straight = tau[:, None] * chord
    assert _tip_progress_deviation(straight) == pytest.approx(0.0, abs=1e-12)
    exact, _ = quad(lambda u: abs(float(minimum_jerk(np.array(u))) - u), 0.0, 1.0, points=[0.5])
    # The integral is 3/32; the mean of n + 1 samples is the trapezoid rule times n / (n + 1).
    assert _tip_progress_deviation(minimum_jerk(tau)[:, None] * chord) == pytest.approx(exact, rel=1e-3)
    # A sideways excursion off the chord does not count as progress.
    bowed = straight + np.sin(np.pi * tau)[:, None] * np.array([0.4, 0.3])
    assert _tip_progress_deviation(bowed) == pytest.approx(0.0, abs=1e-12)


def test_reach_scales_change_only_what_they_name(trunk):
    kw = dict(n_trials=1, seed=9, trunk=trunk, duration_range_s=(1.0, 1.0))
    _, base = generate_reaching_trials(**kw)
    _, bent = generate_reaching_trials(**kw, bend_scale=1.5)
    assert bent.duration_s == base.duration_s
    d_base, d_bent = base.segment_forces_N[0][..., 0], bent.segment_forces_N[0][..., 0]
    np.testing.assert_allclose(d_bent, 1.5 * d_base, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(bent.segment_forces_N[0][..., 2], base.segment_forces_N[0][..., 2])


def test_bad_ablation_options_are_user_errors(capsys):
    with pytest.raises(InputError):
        generate_reaching_trials(1, 0, progress_profile="cubic")
    with pytest.raises(InputError):
        generate_reaching_trials(1, 0, bump_width_scale=0.0)
    with pytest.raises(InputError):
        reproduce(2, 0, progress=False, shapes_from="markers")
    with pytest.raises(InputError):
        reproduce(2, 0, progress=False, targets="spline")
    assert ablation_main(["--variants", "nonsense", "--json", "unused.json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nonsense" in err[0]


def test_trials_are_scored_in_their_kinematic_class():
    """As the paper's Table 1: B and BE are the thresholds' classes, "none" is kept apart."""
    result = reproduce(3, 2, progress=False, smoothness_weight=3e-6,
                       trial_options={"duration_range_s": (1.0, 1.0)})
    err = result["errors"]
    labels = {int(k): v for k, v in result["movement_classes"].items()}
    assert err["n_trials"] == {c: sum(v == c for v in labels.values()) for c in ("B", "BE", "none")}
    assert err["n_trials"]["none"] >= 1  # this seed has an unclassified trial, so the split is exercised
    for row in err["per_trial"]:
        assert row["movement_class"] == labels[row["trial"]]
    for cls in ("B", "BE", "none"):
        mine = [r["tip_rmae_pct"] for r in err["per_trial"] if r["movement_class"] == cls]
        assert (err[f"tip_rmae_{cls}"] is None) if not mine else err[f"tip_rmae_{cls}"] == pytest.approx(np.mean(mine))
    assert set(err["unclassified_trials"]) == {str(k) for k, v in labels.items() if v == "none"}

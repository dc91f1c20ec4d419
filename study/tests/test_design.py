"""Cases of grids, samples and explicit cases: order, stratification, seeds and
the distributions' moments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clunk_study import design, spec

HEAD = """\
[fmu]
path = "@FMU@"

[scenario]
input = "@SCENARIOS@/tipin_B_in.csv"
"""


def load(write_study, body):
    study = spec.load(write_study(HEAD + body))
    return study, design.cases(study)


def test_a_grid_is_full_factorial_with_the_first_parameter_slowest(write_study):
    _, cases = load(
        write_study,
        """
[parameters]
"finalDrive.backlash" = { range = [2e-5, 8e-5], num = 4 }
"clutch.k11" = { values = [5.0, 50.0, 500.0], also = ["clutch.k12"] }
"solver.method" = [0, 1]
""",
    )
    assert len(cases) == 4 * 3 * 2
    assert [c.values["finalDrive.backlash"] for c in cases[:7]] == pytest.approx([2e-5] * 6 + [4e-5])
    assert [c.values["clutch.k11"] for c in cases[:6]] == [5.0, 5.0, 50.0, 50.0, 500.0, 500.0]
    assert all(c.settings["clutch.k12"] == c.settings["clutch.k11"] for c in cases)
    assert all(isinstance(c.settings["solver.method"], int) for c in cases)
    assert len({tuple(c.values.values()) for c in cases}) == len(cases)


MC = """
[design]
kind = "{kind}"
samples = {n}
seed = {seed}

[parameters]
"gear3.backlash" = {{ normal = [4e-5, 4e-6], truncate = [3.4e-5, 4.6e-5] }}
"finalDrive.backlash" = {{ triangular = [3e-5, 4e-5, 8e-5] }}
"driveShaft.lash" = {{ uniform = [0.004, 0.006] }}
"inputSpline.lash" = {{ normal = [0.0026, 0.0002] }}
"""


def test_latin_hypercube_hits_every_stratum_once(write_study):
    n = 200
    study, cases = load(write_study, MC.format(kind="latin-hypercube", n=n, seed=7))
    u = design.unit_samples("latin-hypercube", n, 4, 7)
    for j in range(4):
        assert sorted(np.floor(u[:, j] * n).astype(int)) == list(range(n))
    x = np.array([[c.values[p.name] for p in study.parameters] for c in cases])
    # The uniform lash is the stratified unit sample scaled: one value per 1/n of its span.
    strata = np.floor((x[:, 2] - 0.004) / 0.002 * n).astype(int)
    assert sorted(strata) == list(range(n))


def test_samples_repeat_with_their_seed_and_change_without(write_study):
    _, a = load(write_study, MC.format(kind="monte-carlo", n=50, seed=1))
    _, b = load(write_study, MC.format(kind="monte-carlo", n=50, seed=1))
    _, c = load(write_study, MC.format(kind="monte-carlo", n=50, seed=2))
    assert [x.values for x in a] == [x.values for x in b]
    assert [x.values for x in a] != [x.values for x in c]


def test_the_distributions_have_their_moments(write_study):
    n = 20000
    study, cases = load(write_study, MC.format(kind="monte-carlo", n=n, seed=11))
    x = {p.name: np.array([c.values[p.name] for c in cases]) for p in study.parameters}

    def mean_within(values, mean, sd):
        # Five standard errors of the sample mean: fails by chance about once in 2 million.
        assert abs(values.mean() - mean) < 5 * sd / math.sqrt(n)

    g = x["gear3.backlash"]
    assert g.min() >= 3.4e-5 and g.max() <= 4.6e-5
    # Truncated at ±1.5 sd the normal keeps its mean; its sd shrinks to 0.7370 of the untruncated.
    mean_within(g, 4e-5, 4e-6)
    assert g.std() == pytest.approx(4e-6 * 0.7370, rel=0.03)
    f = x["finalDrive.backlash"]
    assert f.min() >= 3e-5 and f.max() <= 8e-5
    triangular_sd = math.sqrt((3e-5**2 + 4e-5**2 + 8e-5**2 - 3e-5 * 4e-5 - 3e-5 * 8e-5 - 4e-5 * 8e-5) / 18)
    mean_within(f, (3e-5 + 4e-5 + 8e-5) / 3, triangular_sd)
    d = x["driveShaft.lash"]
    mean_within(d, 0.005, 0.002 / math.sqrt(12))
    s = x["inputSpline.lash"]
    mean_within(s, 0.0026, 0.0002)
    assert s.std() == pytest.approx(0.0002, rel=0.03)


def test_explicit_cases_keep_their_labels_and_values(write_study):
    _, cases = load(
        write_study,
        """
[[case]]
label = "stiff"
"clutch.k11" = 500.0

[[case]]
label = "soft and cold"
"clutch.k11" = 5.0
"transaxle.oilTemperature" = 253.15
""",
    )
    assert [(c.label, c.settings) for c in cases] == [
        ("stiff", {"clutch.k11": 500.0}),
        ("soft and cold", {"clutch.k11": 5.0, "transaxle.oilTemperature": 253.15}),
    ]

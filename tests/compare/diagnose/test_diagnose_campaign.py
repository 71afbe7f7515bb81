"""The fast subset of the diagnosis campaign, in CI.

33 cases of tests/campaign (independent truth models of other structure than the library's:
lumped and distributed screws, four damping forms, 1-5 % noise or lab-style time-domain H1
with coherence, 2-4 positions, varying FRF sets; 11 classes, 3 cases each: none, 5 single
library effects, outside the library, 2 two-effect combinations, a fixed-fixed screw and a
rocking slide) run through ``slides diagnose configs/hembrug100.yaml MANIFEST --json``
exactly as the external check runs it, and scored by tests/campaign/score.py on the cases at
the design's nominal values against floors below the campaign's goals (:data:`FLOORS`; the
goals, tests/campaign/score.py GOALS, are benchmark figures over 200 cases; the robust cases
are reported by the benchmark, not asserted).

Slow (6-30 s of diagnosis per case, more on a loaded machine): skipped unless
``SLIDES_CAMPAIGN=1``. ``SLIDES_CAMPAIGN_WORKERS`` (default 2) sets the parallel
diagnoses, ``SLIDES_CAMPAIGN_N`` (default 33: three of every class) the number of cases. The full campaign with the confusion matrix is
tests/benchmarks/diagnose_campaign.py.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

pytestmark = [
    pytest.mark.campaign,
    pytest.mark.skipif(
        os.environ.get("SLIDES_CAMPAIGN") != "1",
        reason="the diagnosis campaign is slow: set SLIDES_CAMPAIGN=1 to run it",
    ),
]

N_FAST = int(os.environ.get("SLIDES_CAMPAIGN_N", "33"))  # CI's subset: 3 x 11 classes


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    from campaign import cases, measure, run, score

    out = tmp_path_factory.mktemp("campaign")
    plan = cases.plan(N_FAST, seed=0)
    folders = [measure.write_case(c, out / c.id).parent for c in plan]
    workers = int(os.environ.get("SLIDES_CAMPAIGN_WORKERS", "2"))
    verdicts = run.run_all(folders, workers=workers, timeout=900.0)
    nominal = [v for v in verdicts if not v["robust"]]
    report = "\n".join(
        [
            score.format_confusion(verdicts),
            score.format_figures(score.figures(nominal), "nominal cases"),
            score.format_failures(verdicts),
        ]
    )
    return score.figures(nominal), report


#: CI's floors on the 33 cases: one case in 33 is 3-5 % of a figure, so the campaign's goals
#: (score.GOALS, measured on 200 cases by tests/benchmarks/diagnose_campaign.py and
#: reported in the README) are not asserted on the subset; these catch a regression.
#: Never worse is not a rate but a rule: no accepted effect may raise a reported error, in
#: every case. top-1 of a fixed-fixed case needs the nut-position effect and, when its
#: candidate carries settings, ``supports == "fixed-fixed"`` (score.verdict).
FLOORS = {
    "top1": (">=", 0.90),
    "wrong_acceptance": ("<=", 0.05),
    "outside_unexplained": (">=", 0.90),
    "error_halved": (">=", 0.90),
    "two_rounds": (">=", 0.80),
    "never_worse": (">=", 1.0),
}


@pytest.mark.parametrize("goal", sorted(FLOORS))
def test_issue_12_campaign_floor(campaign, goal):
    from campaign import score

    fig, report = campaign
    op, threshold = FLOORS[goal]
    assert fig["errors"] == 0, report
    assert fig[goal]["of"] > 0, report
    assert score.meets(fig[goal]["rate"], op, threshold), f"{goal}: {fig[goal]}\n{report}"
    print(report)  # the figures against the goals, in the CI log (pytest -s)

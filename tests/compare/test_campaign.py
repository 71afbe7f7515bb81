"""Issue 12, "Proof by campaign": the fast subset of the diagnosis campaign meets the goals.

30 cases of tests/campaign (independent truth models of other structure than the
library's: lumped and distributed screws, four damping forms, 1-5 % noise, 2-4
positions, varying FRF sets; 9 classes: none, 5 single library effects, outside the
library, 2 two-effect combinations) run through ``slides diagnose
configs/hembrug100.yaml MANIFEST --json`` exactly as the external check runs it, and
scored by tests/campaign/score.py against issue 12's goals (on the cases at the design's
nominal values; the robust cases are reported by the benchmark, not asserted).

Slow (6-30 s of diagnosis per case, more on a loaded machine): skipped unless
``SLIDES_CAMPAIGN=1``. ``SLIDES_CAMPAIGN_WORKERS`` (default 2) sets the parallel
diagnoses. The full campaign with the confusion matrix is
tests/benchmarks/diagnose_campaign.py.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

pytestmark = [
    pytest.mark.campaign,
    pytest.mark.skipif(
        os.environ.get("SLIDES_CAMPAIGN") != "1",
        reason="the diagnosis campaign is slow: set SLIDES_CAMPAIGN=1 to run it",
    ),
]

N_FAST = 30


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


@pytest.mark.parametrize("goal", ["top1", "wrong_acceptance", "outside_unexplained",
                                  "error_halved", "two_rounds"])  # fmt: skip
def test_issue_12_campaign_goal(campaign, goal):
    from campaign import score

    fig, report = campaign
    op, threshold = score.GOALS[goal]
    assert fig["errors"] == 0, report
    assert fig[goal]["of"] > 0, report
    assert score.meets(fig[goal]["rate"], op, threshold), f"{goal}: {fig[goal]}\n{report}"

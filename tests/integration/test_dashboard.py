"""Dashboard data: correct numbers, and only for maintainers."""

from __future__ import annotations

import pytest

from curation import assignment
from curation.dashboard import dashboard_summary
from curation.errors import PermissionDenied
from curation.resolution import run_consensus
from curation.users import add_user
from schemas import Submission
from tests.builders import project_with_items


@pytest.fixture
def project(tmp_path):
    p = project_with_items(tmp_path / "proj", n_items=5, annotators=2)
    add_user(p, "boss", ["maintainer"], "pw")
    add_user(p, "judge", ["adjudicator"], "pw")
    items = []
    for _ in range(3):
        work = assignment.next_item_for(p, "annotator1")
        items.append(work.item.id)
        ranking = ["Move forward", "Stop"]
        assignment.submit(
            p,
            "annotator1",
            work.item.id,
            Submission(
                scene_description="s", motion_prediction="m", ranking=ranking, active_seconds=10.0 * len(items)
            ),
        )
    work = assignment.next_item_for(p, "annotator2")
    assignment.submit(
        p,
        "annotator2",
        work.item.id,
        Submission(scene_description="s", motion_prediction="m", ranking=["Move forward"], active_seconds=7),
    )
    run_consensus(p)
    yield p
    p.close()


def test_numbers(project):
    summary = dashboard_summary(project, "boss")
    assert summary["status"]["by_count"] == {"0": 2, "1": 2, "2": 1}
    pace = {a["annotator"]: a for a in summary["annotators"]}
    assert pace["annotator1"]["submitted"] == 3 and pace["annotator1"]["median_seconds"] == 20.0
    assert pace["annotator2"]["median_seconds"] == 7
    assert summary["actions"]["Move forward"] == 4 and summary["actions"]["Stop"] == 3
    assert summary["set_sizes"]["2"] == 3 and summary["set_sizes"]["1"] == 1
    assert summary["agreement"]["items"] == 1
    assert summary["consensus"]["review"] + summary["consensus"]["auto"] + summary["consensus"]["adjudicate"] == 1


@pytest.mark.parametrize("user", ["annotator1", "judge", "nobody"])
def test_only_maintainers(project, user):
    with pytest.raises(PermissionDenied):
        dashboard_summary(project, user)

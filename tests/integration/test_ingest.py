"""Ingest of real files into a real project: validation per file, duplicates, metadata, idempotence."""

from __future__ import annotations

import hashlib

import pytest
from sqlalchemy import func, select

from curation.errors import IngestError
from curation.ingest import ingest
from curation.project import Project
from curation.storage import items as item_rows
from curation.storage.tables import items
from tests.fixtures.nasty_images import DUPLICATES, UNICODE_NAME, make_nasty_images


@pytest.fixture
def project(tmp_path):
    p = Project.init(tmp_path / "proj")
    yield p
    p.close()


def _items(project):
    with project.db.read() as conn:
        return {i.file_name: i for i in item_rows.list_items(conn)}


def test_nasty_fixture_gets_the_right_reason_per_file(project, tmp_path):
    expected = make_nasty_images(tmp_path / "nasty")
    report = ingest(project, [tmp_path / "nasty"])
    rejected = {path.split("nasty/", 1)[1]: reason for path, reason in report.rejected}
    for name, keyword in expected.items():
        if name == "notes.txt":
            continue  # no image extension: ignored by the folder walk
        if keyword is None:
            assert name not in rejected, f"{name} was rejected: {rejected.get(name)}"
        else:
            assert keyword in rejected[name], f"{name}: {rejected[name]!r} lacks {keyword!r}"
    assert any(p.endswith("notes.txt") for p in report.ignored)
    accepted = [n for n, k in expected.items() if k is None]
    assert len(report.ingested) == len(accepted) - len(DUPLICATES)
    assert [p.split("nasty/", 1)[1] for p, _ in report.duplicates] == list(DUPLICATES)
    stored = _items(project)
    assert UNICODE_NAME.split("/")[-1] in stored
    assert stored["exif_rotated.jpg"].width < stored["exif_rotated.jpg"].height  # displayed orientation


def test_nothing_partial_media_is_the_original_bytes_by_hash(project, tmp_path):
    make_nasty_images(tmp_path / "nasty")
    ingest(project, [tmp_path / "nasty"])
    for item in _items(project).values():
        data = (project.media_dir / item.media_path).read_bytes()
        assert hashlib.sha256(data).hexdigest() == item.sha256
        assert item.id == item.sha256[:16]
    leftovers = [p for p in project.media_dir.rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []
    files = [p for p in project.media_dir.rglob("*") if p.is_file()]
    assert len(files) == len(_items(project))  # no media without a row


def test_rerun_is_idempotent(project, tmp_path):
    make_nasty_images(tmp_path / "nasty")
    first = ingest(project, [tmp_path / "nasty"])
    second = ingest(project, [tmp_path / "nasty"])
    assert second.ingested == []
    assert len(second.duplicates) == len(first.ingested) + len(first.duplicates)
    assert len(second.rejected) == len(first.rejected)
    with project.db.read() as conn:
        assert conn.execute(select(func.count()).select_from(items)).scalar_one() == len(first.ingested)


def test_explicit_non_image_file_is_rejected_not_ignored(project, tmp_path):
    make_nasty_images(tmp_path / "nasty")
    report = ingest(project, [tmp_path / "nasty" / "notes.txt", tmp_path / "missing.jpg"])
    reasons = dict(report.rejected)
    assert "not an image" in reasons[str(tmp_path / "nasty" / "notes.txt")]
    assert "no such file" in reasons[str(tmp_path / "missing.jpg")]


def test_metadata_csv_and_jsonl_fill_item_fields(project, tmp_path):
    make_nasty_images(tmp_path / "nasty")
    (tmp_path / "meta.csv").write_text(
        "file_name,source,sequence_id,frame_index,environment,crowd_density\n"
        "good_rgb.jpg,SCAND,seq_7,3,Outdoor,dense\n"
        "good.png,,seq_8,,indoor,\n"
    )
    ingest(
        project,
        [tmp_path / "nasty" / "good_rgb.jpg", tmp_path / "nasty" / "good.png"],
        metadata=tmp_path / "meta.csv",
        source="own",
    )
    stored = _items(project)
    good = stored["good_rgb.jpg"]
    assert (good.source, good.sequence_id, good.frame_index, good.environment.value) == (
        "SCAND",
        "seq_7",
        3,
        "outdoor",
    )
    assert good.metadata == {"crowd_density": "dense"}
    assert good.prefill().crowd_density.value == "dense"
    assert stored["good.png"].source == "own"  # --source fills what the metadata leaves empty


def test_bad_metadata_value_rejects_that_file_only(project, tmp_path):
    make_nasty_images(tmp_path / "nasty")
    (tmp_path / "meta.jsonl").write_text('{"file_name": "good_rgb.jpg", "environment": "space"}\n')
    report = ingest(
        project,
        [tmp_path / "nasty" / "good_rgb.jpg", tmp_path / "nasty" / "good.png"],
        metadata=tmp_path / "meta.jsonl",
    )
    assert len(report.ingested) == 1
    assert "metadata" in report.rejected[0][1]


@pytest.mark.parametrize(
    ("content", "message"),
    [("name,source\nx.jpg,own\n", "file_name"), ("file_name\na.jpg\na.jpg\n", "appears twice")],
)
def test_unusable_metadata_file_stops_before_anything_is_stored(project, tmp_path, content, message):
    make_nasty_images(tmp_path / "nasty")
    (tmp_path / "meta.csv").write_text(content)
    with pytest.raises(IngestError, match=message):
        ingest(project, [tmp_path / "nasty"], metadata=tmp_path / "meta.csv")
    assert _items(project) == {}

"""The procedural scene generator: deterministic files, protocol-true references, plausible annotators."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from curation.synth import SynthSummary, synthesize
from curation.synth.generate import DIFFICULTY_SHARES
from curation.synth.protocol import difficulty_level, judge_actions, scene_attributes
from curation.synth.scene import Camera, Obstacle, Pedestrian, Scene, SceneStyle, Strip
from curation.synth.writer import METADATA_COLUMNS, iter_scenes, simulated_annotations
from schemas import (
    ACTIONS,
    Action,
    Environment,
    Judgement,
    Ranking,
    SceneAttributes,
    Submission,
    default_tie_order,
    derive_ranking,
)

ATTRIBUTES = ("environment", "crowd_density", "route_options", "influential_pedestrians", "static_obstacles")


def _jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def _all_bytes(*roots: Path) -> dict[str, bytes]:
    files = {}
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.is_file():
                files[f"{root.name}/{path.relative_to(root)}"] = path.read_bytes()
    return files


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> SynthSummary:
    base = tmp_path_factory.mktemp("synth")
    return synthesize(base / "out", n=30, seed=11, annotations=base / "simulated.jsonl", noise=0.2)


# ------------------------------------------------------------------------------------------------ files


def test_same_seed_gives_identical_bytes_and_another_seed_does_not(tmp_path: Path) -> None:
    first = synthesize(tmp_path / "a", n=8, seed=3, annotations=tmp_path / "a.jsonl", noise=0.3)
    second = synthesize(tmp_path / "b", n=8, seed=3, annotations=tmp_path / "b.jsonl", noise=0.3)
    other = synthesize(tmp_path / "c", n=8, seed=4, annotations=tmp_path / "c.jsonl", noise=0.3)
    assert _all_bytes(first.out) == {k.replace("b/", "a/", 1): v for k, v in _all_bytes(second.out).items()}
    assert first.annotations.read_bytes() == second.annotations.read_bytes()
    assert (first.out / "images" / "scene_00001.jpg").read_bytes() != (
        other.out / "images" / "scene_00001.jpg"
    ).read_bytes()
    assert first.reference.read_bytes() != other.reference.read_bytes()


def test_a_shorter_run_is_a_prefix_of_a_longer_one(tmp_path: Path) -> None:
    short = synthesize(tmp_path / "short", n=5, seed=9)
    long = synthesize(tmp_path / "long", n=12, seed=9)
    assert _jsonl(long.reference)[:5] == _jsonl(short.reference)
    image = "images/scene_00005.jpg"
    assert (short.out / image).read_bytes() == (long.out / image).read_bytes()
    stream = [(s.sequence_id, s.answer.ranking, s.answer.scene_description) for s in iter_scenes(60, 9)]
    for n in (1, 2, 4, 7, 13, 31):  # cuts inside sequences of every length
        assert [
            (s.sequence_id, s.answer.ranking, s.answer.scene_description) for s in iter_scenes(n, 9)
        ] == stream[:n]


def test_counts_names_and_metadata_header(run: SynthSummary) -> None:
    images = sorted(p.name for p in (run.out / "images").iterdir())
    assert run.images == 30 and images == [f"scene_{i:05d}.jpg" for i in range(1, 31)]
    with run.metadata.open(encoding="utf-8", newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert tuple(reader.fieldnames or ()) == METADATA_COLUMNS
    assert [r["file_name"] for r in rows] == images
    assert {r["source"] for r in rows} == {"synthetic"}
    reference = _jsonl(run.reference)
    assert [r["file_name"] for r in reference] == images
    assert all(r["reason"] == "synthetic scene geometry" for r in reference)
    for row, ref in zip(rows, reference, strict=True):
        assert {k: row[k] for k in ATTRIBUTES} == {k: str(ref[k]) for k in ATTRIBUTES}
    simulated = _jsonl(run.annotations)
    assert len(simulated) == 60
    assert [r["annotator"] for r in simulated[:4]] == ["sim_annotator_a", "sim_annotator_b"] * 2
    assert sum(run.difficulty.values()) == 30


def test_sequences_are_runs_of_consecutive_frames(run: SynthSummary) -> None:
    with run.metadata.open(encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    lengths: dict[str, list[int]] = {}
    for row in rows:
        lengths.setdefault(row["sequence_id"], []).append(int(row["frame_index"]))
    assert list(lengths) == sorted(lengths)  # sequences do not interleave
    for frames in lengths.values():
        assert frames == list(range(len(frames)))
    assert all(3 <= len(f) <= 8 for f in list(lengths.values())[:-1])
    assert run.sequences == len(lengths) > 1


def test_images_are_camera_frames_not_flat_fills(run: SynthSummary) -> None:
    for path in sorted((run.out / "images").iterdir())[:10]:
        with Image.open(path) as image:
            assert image.format == "JPEG" and image.mode == "RGB" and image.size == (640, 480)
            pixels = np.asarray(image.convert("L"), dtype=np.float32)
        blocks = pixels.reshape(60, 8, 80, 8).mean(axis=(1, 3))
        assert blocks.std() > 15  # large-scale structure (sky, ground, walls, figures), not just sensor grain
        assert np.abs(np.diff(blocks, axis=0)).max() > 40  # at least one sharp edge somewhere


def test_progress_counts_every_scene(tmp_path: Path) -> None:
    seen: list[int] = []
    synthesize(tmp_path / "out", n=6, seed=1, progress=seen.append)
    assert seen == [1, 2, 3, 4, 5, 6]


def test_rerun_replaces_earlier_output_and_failure_leaves_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    synthesize(out, n=7, seed=2)
    (out / "notes.txt").write_text("keep me")
    synthesize(out, n=3, seed=2)
    assert len(list((out / "images").iterdir())) == 3 and (out / "notes.txt").exists()

    def fail_at_two(done: int) -> None:
        if done == 2:
            raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        synthesize(tmp_path / "other", n=5, seed=2, annotations=tmp_path / "sim.jsonl", progress=fail_at_two)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize(("n", "noise"), [(0, 0.1), (-3, 0.1), (2, -0.1), (2, 1.5)])
def test_bad_arguments_raise_value_error(tmp_path: Path, n: int, noise: float) -> None:
    with pytest.raises(ValueError, match=r"noise|number of scenes"):
        synthesize(tmp_path / "out", n=n, seed=1, noise=noise)
    assert not (tmp_path / "out").exists()


def test_output_path_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "out").write_text("")
    with pytest.raises(ValueError, match="not a directory"):
        synthesize(tmp_path / "out", n=1, seed=1)


# --------------------------------------------------------------------------------------------- protocol


def test_reference_rankings_follow_from_recomputed_judgements(run: SynthSummary) -> None:
    reference = _jsonl(run.reference)
    for item, ref in zip(iter_scenes(30, 11), reference, strict=True):
        judgements = {a: o.judgement for a, o in judge_actions(item.scene).items()}
        ranking = Ranking.of(ref["ranking"])
        assert ranking == derive_ranking(judgements, traffic_side="keep_right")
        moves_comfortable = any(judgements[a] is Judgement.COMFORTABLE for a in ACTIONS[:5])
        assert (Action.STOP in ranking) == (not moves_comfortable)
        assert SceneAttributes(**{k: ref[k] for k in ATTRIBUTES}) == item.answer.attributes
        assert ref["scene_description"].strip() and ref["motion_prediction"].strip()


def _style() -> SceneStyle:
    grey = (128, 128, 128)
    return SceneStyle((grey, grey), grey, grey, grey, grey, grey, "plain", 0)


def _scene(width: float, people: tuple[Pedestrian, ...] = (), things: tuple[Obstacle, ...] = ()) -> Scene:
    walkway = (Strip(0.0, -5.0, 0.0, 60.0, width),)
    return Scene(Environment.OUTDOOR, Camera(), walkway, people, things, (), _style())


def _standing(x: float, z: float) -> Pedestrian:
    grey = (100, 100, 100)
    return Pedestrian(x, z, 0.0, 0.0, 1.7, grey, grey, grey, grey, 0.0)


def _ranking(scene: Scene) -> list[str]:
    return derive_ranking({a: o.judgement for a, o in judge_actions(scene).items()}).names


def test_empty_wide_plaza_allows_everything_but_stop() -> None:
    ranking = _ranking(_scene(9.0))
    assert ranking == [a.value for a in default_tie_order("keep_right") if a is not Action.STOP]


def test_narrow_path_rules_out_turning_off_it() -> None:
    assert _ranking(_scene(2.2)) == ["Move forward"]


def test_person_standing_ahead_blocks_forward_and_one_beside_makes_it_uncomfortable() -> None:
    blocked = judge_actions(_scene(6.0, (_standing(0.0, 2.0),)))
    assert blocked[Action.MOVE_FORWARD].judgement is Judgement.EXCLUDED
    assert blocked[Action.MOVE_FORWARD].cause == "pedestrian"
    beside = judge_actions(_scene(6.0, (_standing(1.0, 2.0),)))
    assert beside[Action.MOVE_FORWARD].judgement is Judgement.UNCOMFORTABLE
    assert beside[Action.MOVE_FORWARD_LEFT].judgement is Judgement.COMFORTABLE
    assert beside[Action.MOVE_FORWARD_RIGHT].judgement is Judgement.EXCLUDED


def test_blocked_corridor_leaves_stop_as_the_only_action() -> None:
    crate = Obstacle("crate", 0.0, 1.4, 1.2, 0.3, 0.6, (150, 110, 66))
    assert _ranking(_scene(2.6, things=(crate,))) == ["Stop"]


def test_difficulty_mix_is_close_to_the_papers() -> None:
    levels = [difficulty_level(item.answer.attributes) for item in iter_scenes(240, 5)]
    for level, share in DIFFICULTY_SHARES.items():
        assert abs(levels.count(level) / len(levels) - share) < 0.08, level
    assert scene_attributes(_scene(4.0)).route_options == 1


# ------------------------------------------------------------------------------------------- annotators


def _submission(record: dict) -> Submission:
    return Submission(
        scene_description=record["scene_description"],
        motion_prediction=record["motion_prediction"],
        judgements=record["judgements"],
        tie_order=record["tie_order"],
        ranking=record["ranking"],
        attributes=SceneAttributes(**{k: record[k] for k in ATTRIBUTES}),
        active_seconds=record["active_seconds"],
    )


def test_simulated_annotations_pass_protocol_validation(run: SynthSummary) -> None:
    for record in _jsonl(run.annotations):
        submission = _submission(record)
        assert submission.deviations() == []
        assert submission.ranking is not None and submission.ranking.names == record["ranking"]
        assert sorted(record["tie_order"]) == sorted(a.value for a in ACTIONS)
        assert record["active_seconds"] > 0


def test_without_noise_both_annotators_give_the_reference(tmp_path: Path) -> None:
    summary = synthesize(tmp_path / "out", n=15, seed=21, annotations=tmp_path / "sim.jsonl", noise=0.0)
    reference = {r["file_name"]: r for r in _jsonl(summary.reference)}
    simulated = _jsonl(tmp_path / "sim.jsonl")
    for record in simulated:
        ref = reference[record["file_name"]]
        assert record["ranking"] == ref["ranking"]
        assert {k: record[k] for k in ATTRIBUTES} == {k: ref[k] for k in ATTRIBUTES}
    for a, b in zip(simulated[::2], simulated[1::2], strict=True):
        assert (a["judgements"], a["tie_order"]) == (b["judgements"], b["tie_order"])
        assert a["scene_description"] != b["scene_description"]  # own words, same content


def _disagreement(items: list, noise: float) -> float:
    """Share of scenes where the two rankings differ plus mean (1 − Jaccard) of their action sets."""
    total = 0.0
    for item in items:
        a, b = (answer.ranking for answer in simulated_annotations(item, 7, noise))
        jaccard = len(a.as_set() & b.as_set()) / len(a.as_set() | b.as_set())
        total += (a != b) + (1 - jaccard)
    return total / len(items)


def test_more_noise_means_more_disagreement() -> None:
    items = list(iter_scenes(200, 7))
    levels = [_disagreement(items, noise) for noise in (0.0, 0.1, 0.3, 0.6)]
    assert levels[0] == 0.0
    assert levels == sorted(levels) and len(set(levels)) == 4


def test_moderate_noise_gives_mostly_agreeing_pairs() -> None:
    items = list(iter_scenes(200, 8))
    pairs = [tuple(answer.ranking for answer in simulated_annotations(item, 8, 0.2)) for item in items]
    top_agree = sum(a.top == b.top for a, b in pairs) / len(pairs)
    exact = sum(a == b for a, b in pairs) / len(pairs)
    assert 0.7 < top_agree < 0.97
    assert 0.3 < exact < 0.85

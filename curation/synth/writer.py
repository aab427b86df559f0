"""``synthesize``: procedural scenes on disk — images, ingest metadata, reference answers, simulated annotations.

Everything is a pure function of the seed (string-seeded generators, fixed JPEG settings), so the same seed
gives byte-identical files. Files are assembled in a staging directory and moved into place at the end, so a
failure never leaves a half-written dataset behind.
"""

from __future__ import annotations

import csv
import io
import json
import os
import random
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from curation.errors import CurationError
from curation.synth.annotators import SceneAnswer, SimulatedAnnotation, simulate_annotation
from curation.synth.describe import describe_scene, predict_motion
from curation.synth.generate import generate_sequence, next_difficulty
from curation.synth.protocol import difficulty_level, judge_actions, reference_ranking, scene_attributes
from curation.synth.render import Grain, render_scene
from curation.synth.scene import Scene

METADATA_COLUMNS = (
    "file_name",
    "source",
    "sequence_id",
    "frame_index",
    "environment",
    "crowd_density",
    "route_options",
    "influential_pedestrians",
    "static_obstacles",
)
SOURCE = "synthetic"
REFERENCE_REASON = "synthetic scene geometry"
JPEG_QUALITY = 90
SEQUENCE_LENGTHS = (3, 8)


class SynthOptionError(CurationError, ValueError):
    """``synthesize`` was asked for something impossible (no scenes, noise outside 0–1, a file as OUT)."""


@dataclass
class SynthSummary:
    """What ``synthesize`` wrote, for the CLI to report."""

    images: int
    out: Path
    metadata: Path
    reference: Path
    annotations: Path | None
    sequences: int = 0
    difficulty: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class SynthScene:
    """One generated frame with its place in a sequence and its reference answer."""

    file_name: str
    sequence_id: str
    frame_index: int
    scene: Scene
    answer: SceneAnswer


def reference_answer(scene: Scene) -> SceneAnswer:
    outcomes = judge_actions(scene)
    judgements = {action: outcome.judgement for action, outcome in outcomes.items()}
    return SceneAnswer(
        outcomes=outcomes,
        ranking=reference_ranking(judgements),
        attributes=scene_attributes(scene),
        scene_description=describe_scene(scene),
        motion_prediction=predict_motion(scene, outcomes),
    )


def iter_scenes(n: int, seed: int) -> Iterator[SynthScene]:
    """The first ``n`` scenes of the seed's stream (a prefix of a longer run: scene k never depends on n)."""
    schedule = random.Random(f"maction-synth/{seed}/sequences")
    levels: Counter[str] = Counter()
    produced = 0
    sequence = 0
    while produced < n:
        sequence += 1
        frames = schedule.randint(*SEQUENCE_LENGTHS)
        level = next_difficulty(levels, frames, schedule)
        rng = random.Random(f"maction-synth/{seed}/sequence/{sequence}")
        # The whole sequence is generated even when n cuts it short, so that it never depends on n.
        for frame_index, scene in enumerate(generate_sequence(rng, frames, level)[: n - produced]):
            produced += 1
            answer = reference_answer(scene)
            levels[difficulty_level(answer.attributes)] += 1
            yield SynthScene(f"scene_{produced:05d}.jpg", f"seq_{sequence:04d}", frame_index, scene, answer)


def simulated_annotations(item: SynthScene, seed: int, noise: float) -> list[SimulatedAnnotation]:
    """Both simulated annotators' answers for one scene (independent of every other scene)."""
    answers = []
    outcomes = item.answer.outcomes
    for annotator in (0, 1):
        rng = random.Random(f"maction-synth/{seed}/annotator/{annotator}/{item.file_name}")
        texts = describe_scene(item.scene, annotator + 1), predict_motion(item.scene, outcomes, annotator + 1)
        answers.append(simulate_annotation(annotator, item.answer, texts, noise, rng))
    return answers


def _metadata_row(item: SynthScene) -> dict[str, object]:
    attributes = item.answer.attributes.model_dump(mode="json")
    return {
        "file_name": item.file_name,
        "source": SOURCE,
        "sequence_id": item.sequence_id,
        "frame_index": item.frame_index,
        **attributes,
    }


def _reference_record(item: SynthScene) -> dict[str, object]:
    return {
        "file_name": item.file_name,
        "ranking": item.answer.ranking.names,
        "scene_description": item.answer.scene_description,
        "motion_prediction": item.answer.motion_prediction,
        **item.answer.attributes.model_dump(mode="json"),
        "reason": REFERENCE_REASON,
    }


def _check_options(out: Path, n: int, noise: float) -> None:
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SynthOptionError(f"the number of scenes must be a whole number of at least 1, got {n!r}")
    if not 0.0 <= float(noise) <= 1.0:
        raise SynthOptionError(f"noise must be between 0 and 1, got {noise!r}")
    if out.exists() and not out.is_dir():
        raise SynthOptionError(f"{out} exists and is not a directory")


def _publish(staging: Path, out: Path) -> None:
    """Move the staged files into ``out``, replacing earlier synthetic output but nothing else."""
    if not out.exists():
        staging.rename(out)
        return
    old_images = staging / ".old-images"
    if (out / "images").exists():
        (out / "images").rename(old_images)
    (staging / "images").rename(out / "images")
    for name in ("metadata.csv", "reference.jsonl"):
        os.replace(staging / name, out / name)


def synthesize(
    out: Path,
    n: int,
    seed: int,
    annotations: Path | None = None,
    noise: float = 0.1,
    progress: Callable[[int], None] | None = None,
) -> SynthSummary:
    """Write ``n`` synthetic scenes to ``out`` (and two simulated annotators' answers to ``annotations``).

    ``progress(k)`` is called after each scene with the number of scenes finished.
    """
    out = Path(out)
    _check_options(out, n, noise)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    pending: Path | None = None
    if annotations is not None:
        annotations = Path(annotations)
        annotations.parent.mkdir(parents=True, exist_ok=True)
        pending = annotations.with_name(f".{annotations.name}.partial")
    levels: Counter[str] = Counter()
    sequences = set()
    try:
        images = staging / "images"
        images.mkdir()
        grain = Grain.make(np.random.default_rng(random.Random(f"maction-synth/{seed}/grain").getrandbits(64)))
        with (
            open(staging / "metadata.csv", "w", newline="", encoding="utf-8") as metadata,
            open(staging / "reference.jsonl", "w", encoding="utf-8") as reference,
            open(pending, "w", encoding="utf-8") if pending else io.StringIO() as simulated,
        ):
            rows = csv.DictWriter(metadata, fieldnames=METADATA_COLUMNS, lineterminator="\n")
            rows.writeheader()
            for done, item in enumerate(iter_scenes(n, seed), start=1):
                buffer = io.BytesIO()
                image = render_scene(item.scene, grain, tile=done)
                image.save(buffer, "JPEG", quality=JPEG_QUALITY, optimize=False)
                (images / item.file_name).write_bytes(buffer.getvalue())
                rows.writerow(_metadata_row(item))
                reference.write(json.dumps(_reference_record(item), ensure_ascii=False) + "\n")
                if pending:
                    for answer in simulated_annotations(item, seed, noise):
                        simulated.write(json.dumps(answer.record(item.file_name), ensure_ascii=False) + "\n")
                levels[difficulty_level(item.answer.attributes)] += 1
                sequences.add(item.sequence_id)
                if progress:
                    progress(done)
        _publish(staging, out)
        if pending and annotations:
            os.replace(pending, annotations)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if pending and pending.exists():
            pending.unlink()
    return SynthSummary(
        images=n,
        out=out,
        metadata=out / "metadata.csv",
        reference=out / "reference.jsonl",
        annotations=annotations,
        sequences=len(sequences),
        difficulty={level: levels[level] for level in ("easy", "medium", "difficult")},
    )

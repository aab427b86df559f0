"""Exports round-trip: real images in a real project, written to OUT and read back with ``datasets``."""

from __future__ import annotations

import hashlib
import io
import json
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pyarrow.parquet as pq
import pytest
import yaml
from datasets import ClassLabel, DatasetDict, load_dataset
from huggingface_hub import HfApi
from huggingface_hub.errors import HfHubHTTPError
from PIL import Image

from curation.export import DatasetStats, ExportError, PushError, export_dataset, push_dataset
from curation.export import card as card_module
from curation.export import exporter as exporter_module
from curation.export.hf import ParquetShards, hf_row
from curation.export.samples import build_samples
from curation.project import Project
from curation.prompts import SYSTEM_PROMPT_VARIANTS, system_prompt
from schemas import ACTION_NAMES, Action, Item, Ranking, SceneAttributes
from schemas.records import DIFFICULTY_LEVELS, ConsensusTier, DecisionKind, ResolvedRecord

# Names that cannot occur in an export by accident: finding one means a real identity leaked.
ANNOTATORS = ("Zephyrine Quillfeather", "Bartholomew Oakenshaw", "Ysolde Marchetti")
ADJUDICATOR = "Cornelius Vandermeer"
RANKINGS = (
    (Action.MOVE_FORWARD, Action.MOVE_FORWARD_RIGHT, Action.STOP),
    (Action.TURN_LEFT,),
    (Action.MOVE_FORWARD_LEFT, Action.MOVE_FORWARD, Action.TURN_LEFT, Action.STOP),
    (Action.STOP,),
    tuple(Action),
    (Action.MOVE_FORWARD_RIGHT, Action.TURN_RIGHT),
)
N_RECORDS = 12  # every fourth record is a test sample: 9 train, 3 test


def write_image(project: Project, index: int) -> Item:
    """A small real image in the project's media store: JPEGs, a PNG, and an RGBA PNG that must be re-encoded."""
    size = (64 + 8 * index, 48 + 4 * index)
    colour = (20 * index % 256, 255 - 10 * index, 90)
    buffer = io.BytesIO()
    if index % 5 == 4:
        Image.new("RGBA", size, (*colour, 128)).save(buffer, "PNG")
        extension = ".png"
    elif index % 3 == 2:
        Image.new("RGB", size, colour).save(buffer, "PNG")
        extension = ".png"
    else:
        Image.new("RGB", size, colour).save(buffer, "JPEG", quality=90)
        extension = ".jpg"
    data = buffer.getvalue()
    sha = hashlib.sha256(data).hexdigest()
    media_path = f"{sha[:2]}/{sha}{extension}"
    (project.media_dir / media_path).parent.mkdir(parents=True, exist_ok=True)
    (project.media_dir / media_path).write_bytes(data)
    return Item(
        id=sha[:16],
        sha256=sha,
        file_name=f"frame_{index:03d}{extension}",
        media_path=media_path,
        width=size[0],
        height=size[1],
        source="synthetic" if index % 2 else "SCAND",
        sequence_id=f"seq_{index // 3}",
        frame_index=index % 3,
        position=index,
    )


def make_record(item: Item, index: int, **changes: Any) -> ResolvedRecord:
    tier = (ConsensusTier.AUTO, ConsensusTier.REVIEW, ConsensusTier.ADJUDICATE)[index % 3]
    decision = DecisionKind.AUTO if tier is ConsensusTier.AUTO else DecisionKind.ACCEPT_SUGGESTION
    fields: dict[str, Any] = {
        "item": item,
        "ranking": Ranking.of(RANKINGS[index % len(RANKINGS)]),
        "scene_description": f"Scene {index}: two pedestrians ahead on the left, the corridor is clear.",
        "motion_prediction": f"Motion {index}: they keep walking away from the robot.",
        "attributes": SceneAttributes(
            environment="indoor" if index % 2 else "outdoor",
            route_options=1 + index % 3,
            influential_pedestrians=0,
        ),
        "tier": tier,
        "decision": decision,
        "decided_by": None if tier is ConsensusTier.AUTO else ADJUDICATOR,
        "annotators": (ANNOTATORS[index % 3], ANNOTATORS[(index + 1) % 3]),
        "difficulty": DIFFICULTY_LEVELS[index % 3],
        "difficulty_factors": ("road",) if index % 3 else (),
        "split": "test" if index % 4 == 0 else "train",
    }
    fields.update(changes)
    return ResolvedRecord(**fields)


@pytest.fixture()
def project(tmp_path: Path) -> Iterator[Project]:
    with Project.init(tmp_path / "project") as p:
        yield p


@pytest.fixture()
def records(project: Project) -> list[ResolvedRecord]:
    return [make_record(write_image(project, i), i) for i in range(N_RECORDS)]


def load(out: Path, tmp_path: Path) -> DatasetDict:
    result = load_dataset(str(out), cache_dir=str(tmp_path / "hf-cache"))
    assert isinstance(result, DatasetDict)
    return result


def leftovers(out: Path) -> list[str]:
    """Whatever sits next to OUT: staging or set-aside directories an export must never leave behind."""
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name) if out.parent.exists() else []


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


# ----------------------------------------------------------------------------------------------- HF parquet


def test_hf_export_round_trips_through_load_dataset(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    report = export_dataset(records, project, out)
    assert dict(report.counts) == {"train": 9, "test": 3}
    assert report.formats == ("hf", "vila") and report.system_prompt_variant == "meta+com-ai"
    assert sorted(p.name for p in (out / "data").iterdir()) == [
        "test-00000-of-00001.parquet",
        "train-00000-of-00001.parquet",
    ]

    ds = load(out, tmp_path)
    assert set(ds) == {"train", "test"}
    assert (ds["train"].num_rows, ds["test"].num_rows) == (9, 3)
    features = ds["train"].features
    assert isinstance(features["actions"].feature, ClassLabel)
    assert features["actions"].feature.names == list(ACTION_NAMES)
    assert features["difficulty"].names == ["easy", "medium", "difficult"]

    by_id = {r.item.id: r for r in records}
    for split in ("train", "test"):
        for row in ds[split]:
            record = by_id[row["id"]]
            assert record.split == split
            assert [ACTION_NAMES[a] for a in row["actions"]] == record.ranking.names
            assert row["answer"] == record.ranking.format()
            assert features["difficulty"].int2str(row["difficulty"]) == record.difficulty
            (image,) = row["images"]
            assert image.size == (record.item.width, record.item.height)
            assert image.mode in {"RGB", "L"}
            messages = row["messages"]
            assert messages[0] == {"role": "system", "content": [{"type": "text", "text": system_prompt("mcp")}]}
            assert [m["role"] for m in messages[1:]] == ["user", "assistant"] * 3
            users = [m for m in messages if m["role"] == "user"]
            assert users[0]["content"][0] == {"type": "image", "text": None}
            assert all(part["type"] == "text" for m in messages if m is not users[0] for part in m["content"])
            questions = project.config.questions
            assert [m["content"][-1]["text"] for m in users] == [
                questions.scene_observation,
                questions.motion_prediction,
                questions.action_generation,
            ]
            assistants = [m["content"][0]["text"] for m in messages if m["role"] == "assistant"]
            assert assistants == [record.scene_description, record.motion_prediction, row["answer"]]
            assert row["annotators"] and all(a.startswith("annotator_") for a in row["annotators"])
    # ingest order within a split
    assert ds["test"]["id"] == [r.item.id for r in records if r.split == "test"]


def test_pseudonyms_are_stable_by_sorted_name_and_no_real_name_is_written(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out)
    ds = load(out, tmp_path)
    ordered = sorted(ANNOTATORS)
    expected = {r.item.id: [f"annotator_{ordered.index(n) + 1:02d}" for n in r.annotators] for r in records}
    for split in ds.values():
        for row in split:
            assert row["annotators"] == expected[row["id"]]
    secrets = [*ANNOTATORS, ADJUDICATOR]
    needles = {form for name in secrets for part in (name, *name.split()) for form in (part, part.lower())}
    for path, data in tree(out).items():
        contents = [data]
        if path.endswith(".parquet"):  # compressed pages could hide a name from a plain byte search
            contents.append(json.dumps(pq.read_table(out / path).to_pylist(), default=repr).encode())
        for blob in contents:
            leaked = [n for n in needles if n.encode() in blob]
            assert not leaked, f"{path} contains {leaked}"


def test_every_system_prompt_variant_exports(project, records, tmp_path):
    for variant in (*SYSTEM_PROMPT_VARIANTS, "mcp"):
        out = tmp_path / f"out-{variant}"
        report = export_dataset(records, project, out, system_prompt_variant=variant)
        expected = system_prompt(variant)
        row = load(out, tmp_path)["test"][0]
        registry = yaml.safe_load((out / "vila" / "datasets.yaml").read_text())
        if expected is None:
            assert row["messages"][0]["role"] == "user"
            assert all("system_prompt" not in entry for entry in registry.values())
            assert "`none` variant" in (out / "README.md").read_text()
        else:
            assert row["messages"][0]["content"][0]["text"] == expected
            assert all(entry["system_prompt"] == expected for entry in registry.values())
            assert expected in (out / "README.md").read_text()
        assert len(row["messages"]) == 6 + (expected is not None)
        assert report.system_prompt_variant in SYSTEM_PROMPT_VARIANTS


def test_shards_are_split_by_size_and_still_load(project, records, tmp_path):
    data = tmp_path / "sharded" / "data"
    data.mkdir(parents=True)
    samples = [s for s in build_samples(records, ("q1", "q2", "q3"), None) if s.split == "train"]
    shards = ParquetShards(data, "train", rows_per_group=2, max_shard_bytes=3 * 1024)
    for sample in samples:
        shards.add(hf_row(sample, b"\xff" * 1024, f"{sample.id}.jpg"))
    paths = shards.close()
    assert len(paths) >= 3
    assert [p.name for p in paths] == [f"train-{i:05d}-of-{len(paths):05d}.parquet" for i in range(len(paths))]
    assert not list(data.glob("*.partial"))
    ds = load_dataset("parquet", data_files=[str(p) for p in paths], cache_dir=str(tmp_path / "c"))["train"]
    assert ds["id"] == [s.id for s in samples]
    assert ds.features["actions"].feature.names == list(ACTION_NAMES)


# ------------------------------------------------------------------------------------------------ NVILA/VILA


def test_vila_export(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out, system_prompt_variant="meta")
    vila = out / "vila"
    registry = yaml.safe_load((vila / "datasets.yaml").read_text())
    assert set(registry) == {"maction_dataset_train", "maction_dataset_test"}
    for split in ("train", "test"):
        entry = registry[f"maction_dataset_{split}"]
        assert entry["_target_"] == "llava.data.LLaVADataset"
        assert entry["system_prompt"] == system_prompt("meta")
        data_path = vila / entry["data_path"]
        media_dir = vila / entry["media_dir"]
        samples = json.loads(data_path.read_text())
        assert len(samples) == (3 if split == "test" else 9)
        for sample in samples:
            assert set(sample) == {"id", "image", "conversations"}
            turns = sample["conversations"]
            assert [t["from"] for t in turns] == ["human", "gpt"] * 3
            assert turns[0]["value"].startswith("<image>\n")
            assert all("<image>" not in t["value"] for t in turns[1:])
            with Image.open(media_dir / sample["image"]) as image:
                image.load()
            assert turns[-1]["value"] == next(r for r in records if r.item.id == sample["id"]).ranking.format()
    assert len(list((vila / "images").iterdir())) == N_RECORDS  # written once, shared by the splits


# ------------------------------------------------------------------------------------ refusals and atomicity


def test_refuses_records_without_split_or_difficulty(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    unsplit = [*records[:-1], records[-1].model_copy(update={"split": None})]
    with pytest.raises(ExportError, match=r"maction split") as info:
        export_dataset(unsplit, project, out)
    assert "\n" not in str(info.value)
    untagged = [records[0].model_copy(update={"difficulty": None}), *records[1:]]
    with pytest.raises(ExportError, match=r"maction difficulty"):
        export_dataset(untagged, project, out)
    with pytest.raises(ExportError, match=r"nothing to export.*maction split"):
        export_dataset([], project, out)
    with pytest.raises(ExportError, match=r"more than one record"):
        export_dataset([*records, records[0]], project, out)
    assert leftovers(out) == [] and not out.exists()


def test_unknown_format_or_variant_lists_valid_values(project, records, tmp_path):
    with pytest.raises(ExportError, match=r"valid formats: hf, vila"):
        export_dataset(records, project, tmp_path / "out", formats=["hf", "csv"])
    with pytest.raises(ExportError, match=r"no export format given"):
        export_dataset(records, project, tmp_path / "out", formats=[])
    with pytest.raises(ExportError, match=r"meta\+com-ai.*mcp"):
        export_dataset(records, project, tmp_path / "out", system_prompt_variant="shouty")


def test_existing_out_needs_force_and_force_replaces(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    export_dataset(records[:8], project, out)
    with pytest.raises(ExportError, match=r"exists; use --force"):
        export_dataset(records, project, out)
    assert len(load(out, tmp_path / "a")["train"]) + len(load(out, tmp_path / "a")["test"]) == 8
    export_dataset(records, project, out, force=True)
    assert sum(split.num_rows for split in load(out, tmp_path / "b").values()) == N_RECORDS
    assert leftovers(out) == []


def test_force_never_deletes_a_directory_that_is_not_an_export(project, records, tmp_path):
    precious = tmp_path / "thesis"
    precious.mkdir()
    (precious / "chapter1.tex").write_text("irreplaceable")
    with pytest.raises(ExportError, match=r"does not look like an export"):
        export_dataset(records, project, precious, force=True)
    assert (precious / "chapter1.tex").read_text() == "irreplaceable"


@pytest.mark.parametrize("where", ["card", "image", "swap"])
def test_a_failed_export_leaves_the_previous_out_intact(project, records, tmp_path, monkeypatch, where):
    out = tmp_path / "exports" / "out"
    export_dataset(records[:6], project, out)
    before = tree(out)

    def fail(*args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("injected failure")

    if where == "card":
        monkeypatch.setattr(card_module, "render_card", fail)
    elif where == "image":
        calls = {"n": 0}
        real = exporter_module.encode_for_export

        def fail_on_fifth(path: Path, **kwargs: Any) -> tuple[bytes, str]:
            calls["n"] += 1
            if calls["n"] == 5:
                raise RuntimeError("injected failure")
            return real(path, **kwargs)

        monkeypatch.setattr(exporter_module, "encode_for_export", fail_on_fifth)
    else:
        import os

        real_rename = os.rename

        def rename(src: Any, dst: Any) -> None:
            if Path(src).name.endswith(".partial"):  # moving the new export in fails
                raise OSError("injected failure")
            real_rename(src, dst)

        monkeypatch.setattr(os, "rename", rename)
    with pytest.raises((RuntimeError, OSError), match="injected failure"):
        export_dataset(records, project, out, force=True)
    assert tree(out) == before
    assert leftovers(out) == []


def test_missing_media_is_one_line_naming_the_item(project, records, tmp_path):
    out = tmp_path / "exports" / "out"
    (project.media_dir / records[3].item.media_path).unlink()
    with pytest.raises(ExportError) as info:
        export_dataset(records, project, out)
    assert records[3].item.id in str(info.value) and "\n" not in str(info.value)
    assert leftovers(out) == [] and not out.exists()


def test_report_progress_and_single_format(project, records, tmp_path):
    seen: list[tuple[int, int]] = []
    out = tmp_path / "hf-only"
    report = export_dataset(
        records,
        project,
        out,
        formats=["hf"],
        excluded_unresolved=4,
        stats=DatasetStats(consensus_tiers={"auto": 5, "review": 6, "adjudicate": 5}),
        progress=lambda done, total: seen.append((done, total)),
    )
    assert seen == [(k, N_RECORDS) for k in range(1, N_RECORDS + 1)]
    assert not (out / "vila").exists()
    assert report.bytes_written == sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    assert report.excluded_unresolved == 4
    card = (out / "README.md").read_text()
    assert "4 further items had no final label" in card and "VILA_DATASETS" not in card
    vila_only = tmp_path / "vila-only"
    export_dataset(records, project, vila_only, formats="vila,")
    assert not (vila_only / "data").exists() and (vila_only / "vila" / "train.json").is_file()
    assert "configs:" not in (vila_only / "README.md").read_text()


# ------------------------------------------------------------------------------------------------------ push


@pytest.fixture()
def hub_calls(monkeypatch) -> list[tuple[str, tuple[Any, ...], dict[str, Any]]]:
    calls: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []

    def create_repo(self: HfApi, *args: Any, **kwargs: Any) -> str:
        calls.append(("create_repo", args, kwargs))
        return f"https://huggingface.co/datasets/{args[0] if args else kwargs['repo_id']}"

    def upload_folder(self: HfApi, *args: Any, **kwargs: Any) -> None:
        calls.append(("upload_folder", args, kwargs))

    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)
    monkeypatch.setattr(HfApi, "create_repo", create_repo)
    monkeypatch.setattr(HfApi, "upload_folder", upload_folder)
    return calls


def test_push_creates_a_private_dataset_repo_and_uploads_the_folder(project, records, tmp_path, hub_calls):
    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out)
    url = push_dataset(out, "someone/maction-demo", token="hf_test")
    assert url == "https://huggingface.co/datasets/someone/maction-demo"
    (create, args, kwargs), (upload, _, upload_kwargs) = hub_calls
    assert (create, upload) == ("create_repo", "upload_folder")
    assert args == ("someone/maction-demo",)
    assert kwargs == {"repo_type": "dataset", "private": True, "exist_ok": True}
    assert Path(upload_kwargs["folder_path"]) == out
    assert upload_kwargs["repo_id"] == "someone/maction-demo" and upload_kwargs["repo_type"] == "dataset"
    push_dataset(out, "someone/maction-demo", public=True)
    assert hub_calls[2][2]["private"] is False


def test_push_refuses_offline_and_non_exports(project, records, tmp_path, hub_calls, monkeypatch):
    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out, formats=["vila"])
    with pytest.raises(PushError, match=r"not a dataset export"):
        push_dataset(out, "someone/x")
    with pytest.raises(PushError, match=r"not a directory"):
        push_dataset(tmp_path / "nowhere", "someone/x")
    export_dataset(records, project, out, force=True)
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    with pytest.raises(PushError) as info:
        push_dataset(out, "someone/x")
    message = str(info.value)
    assert "offline" in message and "\n" not in message and "Traceback" not in message
    assert hub_calls == []


def test_push_turns_hub_failures_into_one_line(project, records, tmp_path, monkeypatch):
    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out)
    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)

    def unauthorised(self: HfApi, *args: Any, **kwargs: Any) -> None:
        response = SimpleNamespace(status_code=401, headers={}, request=None)
        message = "401 Client Error: Unauthorized\nInvalid credentials in Authorization header"
        raise HfHubHTTPError(message, response=response)  # type: ignore[arg-type]

    monkeypatch.setattr(HfApi, "create_repo", unauthorised)
    with pytest.raises(PushError, match=r"not authorised") as info:
        push_dataset(out, "someone/x", token="hf_bad")
    assert "\n" not in str(info.value)


def test_push_without_network_is_one_line(project, records, tmp_path, monkeypatch):
    """A real HTTP attempt against a closed local port: the connection error becomes one line."""
    from huggingface_hub import constants

    out = tmp_path / "exports" / "out"
    export_dataset(records, project, out)
    monkeypatch.delenv("HF_HUB_OFFLINE", raising=False)
    monkeypatch.setattr(constants, "ENDPOINT", "http://127.0.0.1:9")
    with pytest.raises(PushError) as info:
        push_dataset(out, "someone/x", token="hf_not_a_real_token")
    assert "\n" not in str(info.value)

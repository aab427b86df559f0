"""The whole pipeline on 789 synthetic scenes, as the README walks it: synth → ingest → import → consensus →
adjudicate → difficulty → split → export → load_dataset → VILA checks → evaluate."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from curation.cli import cli
from curation.prompts import system_prompt
from schemas import ACTION_NAMES

pytestmark = pytest.mark.slow


def invoke(*args: str) -> str:
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    assert result.exit_code == 0, f"maction {' '.join(map(str, args))}: {result.output}"
    return result.stdout


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("e2e")
    scenes, project, out = root / "scenes", root / "project", root / "export"
    invoke("synth", scenes, "--n", "789", "--seed", "1", "--annotations", scenes / "ann.jsonl", "--noise", "0.2")
    invoke("init", project)
    assert "ingested 789" in invoke("ingest", project, scenes, "--metadata", scenes / "metadata.csv")
    assert "imported 1578" in invoke("import-annotations", project, scenes / "ann.jsonl")
    first = json.loads(invoke("consensus", project, "--json"))
    assert first["auto"] + first["review"] + first["adjudicate"] == 789
    assert first["review"] > 0 and first["adjudicate"] > 0
    accepted = json.loads(invoke("consensus", project, "--accept-review", "--by", "lead", "--json"))
    assert accepted["resolved"] == 789 - accepted["adjudicate"]
    decided = invoke("adjudicate", project, "--from", scenes / "reference.jsonl", "--by", "lead")
    assert f"decided {accepted['adjudicate']}," in decided
    again = json.loads(invoke("consensus", project, "--json"))
    assert again["resolved"] == 789  # the human decisions survived a re-run
    difficulty = json.loads(invoke("difficulty", project, "--json"))
    assert difficulty["easy"] + difficulty["medium"] + difficulty["difficult"] == 789
    assert json.loads(invoke("split", project, "--json")) == {"train": 710, "test": 79}
    invoke("export", project, out)
    return {"scenes": scenes, "project": project, "out": out, "root": root}


def test_load_dataset_round_trip(exported):
    from datasets import ClassLabel, load_dataset

    dataset = load_dataset(str(exported["out"]))
    assert {name: len(split) for name, split in dataset.items()} == {"train": 710, "test": 79}
    features = dataset["train"].features
    assert features["actions"].feature == ClassLabel(names=list(ACTION_NAMES))
    assert features["difficulty"].names == ["easy", "medium", "difficult"]
    row = dataset["test"][0]
    messages = row["messages"]
    assert messages[0]["role"] == "system"
    assert messages[0]["content"][0]["text"] == system_prompt("mcp")
    users = [m for m in messages if m["role"] == "user"]
    assert len(users) == 3
    assert [part["type"] for part in users[0]["content"]] == ["image", "text"]
    assert all(part["type"] == "text" for m in users[1:] for part in m["content"])
    assert messages[-1]["role"] == "assistant"
    assert messages[-1]["content"][0]["text"] == row["answer"]
    names = features["actions"].feature.names
    assert row["answer"] == " ".join(f"{i}.{names[a]}" for i, a in enumerate(row["actions"], 1))
    image = row["images"][0]
    assert image.size == (640, 480)
    image.load()


def test_vila_export(exported):
    vila = exported["out"] / "vila"
    train = json.loads((vila / "train.json").read_text())
    test = json.loads((vila / "test.json").read_text())
    assert (len(train), len(test)) == (710, 79)
    for sample in train[:50] + test:
        turns = sample["conversations"]
        assert turns[0]["from"] == "human" and turns[0]["value"].startswith("<image>\n")
        assert [t["from"] for t in turns] == ["human", "gpt"] * 3
        assert all(t["from"] != "system" for t in turns)
    registry = yaml.safe_load((vila / "datasets.yaml").read_text())
    entries = list(registry.values())
    assert all(e["_target_"] == "llava.data.LLaVADataset" for e in entries)
    assert all(e["system_prompt"] == system_prompt("mcp") for e in entries)


def test_evaluate_gold_against_itself(exported):
    out = exported["out"]
    test = json.loads((out / "vila" / "test.json").read_text())
    predictions = exported["root"] / "predictions.jsonl"
    predictions.write_text(
        "\n".join(json.dumps({"id": s["id"], "prediction": s["conversations"][-1]["value"]}) for s in test) + "\n"
    )
    report = json.loads(invoke("evaluate", predictions, "--gold", out, "--by", "difficulty", "--json"))
    overall = report["overall"]
    assert overall["n"] == 79
    assert overall["pred@1"] == 1 and overall["apg"] == 1 and overall["er"] == 0
    assert overall["missing"] == 0 and overall["unparsed"] == 0
    assert sum(group["n"] for group in report["by_difficulty"].values()) == 79
    plot = exported["root"] / "eval.png"
    table = invoke("evaluate", predictions, "--gold", out, "--by", "difficulty", "--plot", plot)
    assert "Pred@1" in table and "MAA" in table and "Difficult" in table
    from PIL import Image

    with Image.open(plot) as picture:
        assert picture.format == "PNG" and picture.width > 800


def test_card_and_prompts(exported):
    card = (exported["out"] / "README.md").read_text()
    assert "710" in card and "79" in card
    assert system_prompt("mcp") in card
    assert "sim_annotator_a" not in card
    written = invoke("prompts", exported["out"], "--split", "test", "--style", "zero-shot")
    path = exported["out"] / "prompts" / "test-zero-shot.jsonl"
    assert "wrote 79 prompts" in written
    first = json.loads(path.read_text().splitlines()[0])
    assert (path.parent / first["image"]).is_file()
    assert first["messages"][0]["content"][0] == {"type": "image"}

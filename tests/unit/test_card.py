"""The dataset card: numbers computed from the records, a header the Hub accepts, texts quoted verbatim."""

from __future__ import annotations

import re
from collections import Counter
from importlib.resources import files
from typing import Any

import pytest
import yaml
from datasets.utils.metadata import MetadataConfigs
from huggingface_hub import DatasetCard

from curation.export import DatasetStats, ExportError, render_card
from curation.export.card import size_category
from curation.prompts import SYSTEM_PROMPT_VARIANTS, system_prompt
from schemas import ACTIONS, Action, Ranking, SceneAttributes
from schemas.config import ProjectConfig
from schemas.records import ConsensusTier, DecisionKind, ResolvedRecord
from tests.builders import fake_item

RANKINGS = (
    (Action.MOVE_FORWARD, Action.STOP),
    (Action.TURN_RIGHT, Action.TURN_LEFT, Action.STOP),
    (Action.MOVE_FORWARD_LEFT,),
    (Action.MOVE_FORWARD, Action.MOVE_FORWARD_RIGHT, Action.MOVE_FORWARD_LEFT),
    (Action.STOP,),
)
SPLITS = ("train", "train", "test", "train", "train", "train", "test")
DIFFICULTIES = ("easy", "medium", "difficult", "medium", "easy")


def make_records(n: int = 17) -> list[ResolvedRecord]:
    records = []
    for i in range(n):
        item = fake_item(
            i,
            seed="card",
            file_name=f"f{i}.jpg",
            source="own",
            sequence_id=f"s{i // 4}",
            frame_index=None,
            position=i,
        )
        tier = (ConsensusTier.AUTO, ConsensusTier.AUTO, ConsensusTier.REVIEW, ConsensusTier.ADJUDICATE)[i % 4]
        records.append(
            ResolvedRecord(
                item=item,
                ranking=Ranking.of(RANKINGS[i % len(RANKINGS)]),
                scene_description="A corridor.",
                motion_prediction="Nobody moves.",
                attributes=SceneAttributes(environment="indoor"),
                tier=tier,
                decision=DecisionKind.AUTO if tier is ConsensusTier.AUTO else DecisionKind.EDIT,
                annotators=("Hildegard Pemberton-Quaye", "Osvaldo Nakashima-Reyes"),
                difficulty=DIFFICULTIES[i % len(DIFFICULTIES)],
                split=SPLITS[i % len(SPLITS)],
            )
        )
    return records


def header_and_body(card: str) -> tuple[dict[str, Any], str]:
    match = re.match(r"---\n(.*?)\n---\n(.*)", card, re.S)
    assert match, "the card must start with a YAML block"
    return yaml.safe_load(match.group(1)), match.group(2)


def table_after(body: str, heading: str) -> list[list[str]]:
    """The rows (header included, rule excluded) of the first Markdown table after ``heading``."""
    lines = body[body.index(heading) :].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]])
    return [rows[0], *rows[2:]]


def test_templates_ship_as_package_data():
    for name in ("dataset_card.md", "card_header.yaml", "usage_hf.md", "usage_vila.md"):
        assert files("data_cards").joinpath(name).is_file()


def test_header_is_accepted_by_huggingface_hub_and_datasets():
    config = ProjectConfig()
    config.project.license = "cc-by-4.0"
    config.project.name = "corridor-nav"
    card = render_card(make_records(), config)
    header, _ = header_and_body(card)
    assert header["license"] == "cc-by-4.0" and header["pretty_name"] == "corridor-nav"
    data = DatasetCard(card).data.to_dict()
    assert data["license"] == "cc-by-4.0"
    assert data["size_categories"] == ["n<1K"]
    assert {"image-text-to-text", "robotics"} <= set(data["task_categories"])
    assert data["configs"] == [
        {
            "config_name": "default",
            "data_files": [{"split": "train", "path": "data/train-*"}, {"split": "test", "path": "data/test-*"}],
        }
    ]
    configs = MetadataConfigs.from_dataset_card_data(DatasetCard(card).data)
    assert configs.get_default_config_name() == "default"
    names = [f["name"] for f in data["dataset_info"]["features"]]
    assert names[:3] == ["id", "file_name", "images"] and "messages" in names and "actions" in names


def test_numbers_match_the_records():
    records = make_records()
    _, body = header_and_body(render_card(records, ProjectConfig()))
    counts = Counter(r.split.value for r in records)
    splits = {row[0]: row[1] for row in table_after(body, "## Splits")[1:]}
    assert splits == {"train": str(counts["train"]), "test": str(counts["test"]), "**total**": str(len(records))}

    n = len(records)
    rows = {row[1]: row for row in table_after(body, "### Action frequencies")[1:]}
    for action in ACTIONS:
        included = sum(action in r.ranking.actions for r in records)
        top1 = sum(r.ranking.top is action for r in records)
        assert rows[action.value][0] == str(action.id)
        assert rows[action.value][2] == f"{included} ({100 * included / n:.1f} %)"
        assert rows[action.value][3] == f"{top1} ({100 * top1 / n:.1f} %)"

    per_split = table_after(body, "Per split:")
    test_records = [r for r in records if r.split.value == "test"]
    assert per_split[0][3] == f"test: including (of {len(test_records)})"
    stop_row = next(row for row in per_split if row[0] == "Stop")
    stops = sum(Action.STOP in r.ranking.actions for r in test_records)
    assert stop_row[3].startswith(f"{stops} (")

    sizes = {row[0]: row[1] for row in table_after(body, "### Set sizes")[1:]}
    size_counts = Counter(len(r.ranking) for r in records)
    for k in range(1, 7):
        assert sizes[str(k)].startswith(f"{size_counts[k]} (")

    difficulty = {row[0]: row for row in table_after(body, "## Difficulty")[1:]}
    for level in ("easy", "medium", "difficult"):
        expected = sum(r.difficulty.value == level and r.split.value == "train" for r in records)
        assert difficulty[level][1].startswith(f"{expected} (")
        assert difficulty[level][3] == str(sum(r.difficulty.value == level for r in records))

    tiers = {row[0]: row[1] for row in table_after(body, "Exported samples by tier")[1:]}
    assert tiers["auto"].startswith(f"{sum(r.tier is ConsensusTier.AUTO for r in records)} (")
    auto = sum(r.decision is DecisionKind.AUTO for r in records)
    assert f"{auto} automatically, {n - auto} by a person" in body


@pytest.mark.parametrize("variant", [*SYSTEM_PROMPT_VARIANTS, "mcp"])
def test_system_prompt_is_quoted_verbatim(variant):
    card = render_card(make_records(), ProjectConfig(), system_prompt_variant=variant)
    prompt = system_prompt(variant)
    if prompt is None:
        assert "`none` variant" in card
    else:
        assert f"```text\n{prompt}\n```" in card


def test_questions_are_quoted_verbatim_even_with_markdown_inside():
    config = ProjectConfig()
    config.questions.scene_observation = "What is | where? Use ```fences``` and *stars*."
    card = render_card(make_records(), config)
    assert f"````text\n{config.questions.scene_observation}\n````" in card
    assert f"```text\n{config.questions.action_generation}\n```" in card


def test_agreement_not_computed_when_absent_and_rendered_when_given():
    records = make_records()
    card = render_card(records, ProjectConfig())
    assert "Agreement statistics: not computed" in card
    assert "Consensus tiers over the whole project: not computed." in card
    per_action = {
        a.value: {"rate_a": 0.5, "rate_b": 0.25, "agreement": 0.75, "kappa": 0.4, "ac1": 0.6} for a in ACTIONS
    }
    per_action["Stop"]["kappa"] = None
    agreement = {
        "items": 42,
        "alpha_masi": 0.6789,
        "alpha_masi_ci": [0.5012, 0.8123],
        "alpha_jaccard": 0.7,
        "alpha_exact": 0.45,
        "exact_set": 0.5,
        "exact_ranking": 0.4,
        "top1_agreement": 0.8,
        "top1_kappa": 0.66,
        "mean_jaccard": 0.75,
        "mean_kendall": 0.1,
        "per_action": per_action,
    }
    stats = DatasetStats(agreement=agreement, consensus_tiers={"auto": 30, "review": 8, "adjudicate": 4})
    _, body = header_and_body(render_card(records, ProjectConfig(), stats=stats, excluded_unresolved=3))
    assert "not computed" not in body
    summary = {row[0]: row[1] for row in table_after(body, "### Agreement")[1:]}
    assert summary["Krippendorff's α (MASI distance)"] == "0.679 (95 % bootstrap CI 0.501 – 0.812)"
    assert summary["items with two annotations"] == "42"
    assert summary["Cohen's κ on the top-1 action"] == "0.660"
    actions = {row[0]: row for row in table_after(body, "Per action")[1:]}
    assert actions["Stop"][4] == "undefined" and actions["Move forward"][4] == "0.400"
    project_tiers = {row[0]: row[1] for row in table_after(body, "Consensus tiers over the whole project")[1:]}
    assert project_tiers == {"auto": "30", "review": "8", "adjudicate": "4"}
    assert "3 further items had no final label" in body


def test_tables_render_and_nothing_is_left_unfilled():
    card = render_card(make_records(), ProjectConfig())
    _, body = header_and_body(card)
    assert "${" not in card
    lines = body.splitlines()
    tables: list[list[str]] = []
    for i, line in enumerate(lines):
        if not line.startswith("|"):
            continue
        if i == 0 or not lines[i - 1].startswith("|"):
            assert lines[i - 1] == "", f"a table needs a blank line before it: {line}"
            tables.append([])
        tables[-1].append(line)
    assert len(tables) >= 12
    for block in tables:
        assert re.fullmatch(r"\|( *:?-{3,}:? *\|)+", block[1]), f"no rule under {block[0]}"
        widths = {len(re.split(r"(?<!\\)\|", row)) for row in block}
        assert len(widths) == 1, f"ragged table: {block[0]}"


def test_no_real_annotator_name_in_the_card():
    card = render_card(make_records(), ProjectConfig())
    for part in ("Hildegard", "Pemberton", "Osvaldo", "Nakashima"):
        assert part not in card
    assert "2 annotators labelled the samples (annotator_01 … annotator_02" in card


def test_size_categories_follow_the_hub_buckets():
    assert [size_category(n) for n in (1, 999, 1000, 9999, 10_000, 250_000)] == [
        "n<1K",
        "n<1K",
        "1K<n<10K",
        "1K<n<10K",
        "10K<n<100K",
        "100K<n<1M",
    ]


def test_the_card_refuses_what_the_export_refuses():
    records = make_records()
    with pytest.raises(ExportError, match="maction split"):
        render_card([records[0].model_copy(update={"split": None})], ProjectConfig())
    with pytest.raises(ExportError, match="valid variants"):
        render_card(records, ProjectConfig(), system_prompt_variant="loud")

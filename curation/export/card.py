"""The dataset card (``OUT/README.md``): a Hub-valid YAML header and sections filled with real numbers.

Prose lives in the ``data_cards`` templates (``string.Template`` placeholders, read with ``importlib.resources``
so they are found after a non-editable install); this module computes every number from the exported samples
and the optional :class:`DatasetStats`, and never prints a number it was not given ("not computed").
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from importlib.resources import files
from string import Template
from typing import Any

import yaml
from datasets import ClassLabel, Features, Image, LargeList, List, Value
from huggingface_hub import DatasetCardData

from curation.export.hf import hf_features
from curation.export.markdown import bullets, count_percent, fenced, number, percent, table
from curation.export.model import DatasetStats, ExportError
from curation.export.samples import SPLIT_ORDER, Sample, build_samples, questions_of, split_counts
from curation.export.vila import registry_prefix
from curation.prompts import resolve_system_variant, system_prompt
from schemas.actions import ACTIONS, default_tie_order
from schemas.config import ProjectConfig
from schemas.records import DIFFICULTY_LEVELS, ConsensusTier, DecisionKind, ResolvedRecord

TEMPLATE_PACKAGE = "data_cards"
SIZE_CATEGORIES = (
    (1_000, "n<1K"),
    (10_000, "1K<n<10K"),
    (100_000, "10K<n<100K"),
    (1_000_000, "100K<n<1M"),
    (10_000_000, "1M<n<10M"),
)
FIELD_DESCRIPTIONS = {
    "id": "item id (content hash of the original image)",
    "file_name": "original file name of the image",
    "images": "the camera image (bytes embedded), as a list of one image",
    "messages": "the three-turn conversation in the HF/TRL chat format (system message first unless `none`)",
    "actions": "the ranked subset of actions, best first",
    "answer": "turn-3 answer: the ranking as text",
    "scene_description": "turn-1 answer: scene observation",
    "motion_prediction": "turn-2 answer: pedestrian motion prediction",
    "difficulty": "easy, medium or difficult",
    "difficulty_factors": "the difficulty factors that fired",
    "environment": "indoor or outdoor (null when unknown)",
    "crowd_density": "none, sparse, moderate or dense",
    "route_options": "distinct traversable routes visible",
    "influential_pedestrians": "pedestrians that influence the action choice",
    "static_obstacles": "none, some or cluttered",
    "source": "where the image comes from (e.g. SCAND, MuSoHu, own)",
    "sequence_id": "recording sequence the frame belongs to",
    "frame_index": "frame number within the sequence",
    "width": "image width in pixels",
    "height": "image height in pixels",
    "consensus_tier": "auto, review or adjudicate: how much the two annotations disagreed",
    "decision": "how the final label was made (auto consensus or an adjudicator's decision)",
    "annotators": "pseudonymous ids of the annotators (annotator_01, …)",
}
DECISION_TEXT = {
    DecisionKind.AUTO: "consensus accepted automatically (annotators agreed)",
    DecisionKind.BULK_REVIEW: "review suggestion accepted in bulk by a maintainer",
    DecisionKind.ACCEPT_A: "adjudicator chose the first annotation",
    DecisionKind.ACCEPT_B: "adjudicator chose the second annotation",
    DecisionKind.ACCEPT_SUGGESTION: "adjudicator accepted the consensus suggestion",
    DecisionKind.EDIT: "adjudicator edited the label",
    DecisionKind.OFFLINE: "adjudicator decision recorded offline",
}
AGREEMENT_ROWS = (
    ("alpha_jaccard", "Krippendorff's α (Jaccard distance)"),
    ("alpha_exact", "Krippendorff's α (exact set, nominal)"),
    ("exact_set", "exact-set agreement rate"),
    ("exact_ranking", "exact-ranking agreement rate"),
    ("top1_agreement", "top-1 agreement rate"),
    ("top1_kappa", "Cohen's κ on the top-1 action"),
    ("mean_jaccard", "mean Jaccard similarity"),
    ("mean_kendall", "mean normalised Kendall distance K^(½)"),
)
FORMAT_TEXT = {"hf": "Hugging Face Parquet (`data/`)", "vila": "NVILA/VILA LLaVA-style JSON (`vila/`)"}


def template(name: str) -> Template:
    return Template(files(TEMPLATE_PACKAGE).joinpath(name).read_text(encoding="utf-8"))


def size_category(n: int) -> str:
    for limit, name in SIZE_CATEGORIES:
        if n < limit:
            return name
    return "n>1T" if n > 10**12 else "other"


def card_header(config: ProjectConfig, n_samples: int, splits: Sequence[str], formats: Sequence[str]) -> str:
    """The YAML header, built and checked with ``DatasetCardData`` (and ``datasets``' check of ``configs``)."""
    from datasets.utils.metadata import MetadataConfigs

    fixed = yaml.safe_load(files(TEMPLATE_PACKAGE).joinpath("card_header.yaml").read_text(encoding="utf-8"))
    header: dict[str, Any] = {
        "license": config.project.license,
        "pretty_name": config.project.name,
        "size_categories": [size_category(n_samples)],
        **(fixed or {}),
    }
    if "hf" in formats:
        header["configs"] = [
            {
                "config_name": "default",
                "data_files": [{"split": split, "path": f"data/{split}-*"} for split in splits],
            }
        ]
        # ``_to_yaml_list`` is how ``datasets`` itself writes features into a card.
        header["dataset_info"] = {"features": hf_features()._to_yaml_list()}
    data = DatasetCardData(**header)
    try:
        MetadataConfigs.from_dataset_card_data(data)
    except ValueError as e:  # pragma: no cover - our own header; guards future edits of card_header.yaml
        raise ExportError(f"the dataset card header is invalid: {e}") from e
    return str(data.to_yaml(original_order=list(header)))


def feature_type(feature: Any) -> str:
    """A reader-friendly type name for the fields table."""
    if isinstance(feature, ClassLabel):
        return "ClassLabel"
    if isinstance(feature, Value):
        return str(feature.dtype)
    if isinstance(feature, Image):
        return "Image"
    if isinstance(feature, List | LargeList):
        return f"list of {feature_type(feature.feature)}"
    if isinstance(feature, dict):
        return "struct {" + ", ".join(f"{k}: {feature_type(v)}" for k, v in feature.items()) + "}"
    return type(feature).__name__


def fields_table(features: Features) -> str:
    rows = [(f"`{name}`", feature_type(f), FIELD_DESCRIPTIONS.get(name, "")) for name, f in features.items()]
    return table(["Field", "Type", "Description"], rows)


# ------------------------------------------------------------------------------------------------ statistics


def _by_split(samples: Sequence[Sample]) -> dict[str, list[Sample]]:
    groups: dict[str, list[Sample]] = {split: [] for split in SPLIT_ORDER}
    for sample in samples:
        groups[sample.split].append(sample)
    return groups


def split_table(samples: Sequence[Sample]) -> str:
    counts = split_counts(samples)
    total = len(samples)
    rows: list[list[object]] = [[split, n, percent(n, total)] for split, n in counts.items()]
    rows.append(["**total**", total, percent(total, total)])
    return table(["Split", "Samples", "Share"], rows, right=(1, 2))


def action_table(samples: Sequence[Sample]) -> str:
    n = len(samples)
    included = Counter(a for s in samples for a in s.record.ranking)
    top1 = Counter(s.record.ranking.top for s in samples)
    rows = [[a.id, a.value, count_percent(included[a], n), count_percent(top1[a], n)] for a in ACTIONS]
    return table(["id", "Action", f"Samples including it (of {n})", "Top-1 (ranked first)"], rows, right=(0, 2, 3))


def action_split_table(samples: Sequence[Sample]) -> str:
    groups = [(split, group) for split, group in _by_split(samples).items() if group]
    headers = ["Action"]
    for split, group in groups:
        headers += [f"{split}: including (of {len(group)})", f"{split}: top-1"]
    rows = []
    for action in ACTIONS:
        row: list[object] = [action.value]
        for _, group in groups:
            row.append(count_percent(sum(action in s.record.ranking.actions for s in group), len(group)))
            row.append(count_percent(sum(s.record.ranking.top is action for s in group), len(group)))
        rows.append(row)
    return table(headers, rows, right=tuple(range(1, len(headers))))


def set_size_table(samples: Sequence[Sample]) -> str:
    groups = {"all": list(samples), **{k: v for k, v in _by_split(samples).items() if v}}
    sizes = {name: Counter(len(s.record.ranking) for s in group) for name, group in groups.items()}
    rows = [[k, *(count_percent(sizes[name][k], len(groups[name])) for name in groups)] for k in range(1, 7)]
    means = [f"{sum(len(s.record.ranking) for s in g) / len(g):.2f}" if g else "–" for g in groups.values()]
    rows.append(["mean", *means])
    return table(["Actions in the subset", *groups], rows, right=tuple(range(1, len(groups) + 1)))


def _tally_table(samples: Sequence[Sample], label: str, values: Sequence[str], key: Any) -> str:
    groups = {k: v for k, v in _by_split(samples).items() if v}
    counts = {name: Counter(key(s) for s in group) for name, group in groups.items()}
    total = Counter(key(s) for s in samples)
    rows = [
        [value, *(count_percent(counts[name][value], len(groups[name])) for name in groups), total[value]]
        for value in values
    ]
    rows.append(["**total**", *(len(g) for g in groups.values()), len(samples)])
    return table([label, *groups, "all"], rows, right=tuple(range(1, len(groups) + 2)))


def difficulty_table(samples: Sequence[Sample]) -> str:
    return _tally_table(samples, "Difficulty", DIFFICULTY_LEVELS, lambda s: s.difficulty.value)


def environment_table(samples: Sequence[Sample]) -> str:
    return _tally_table(
        samples, "Environment", ["indoor", "outdoor", "unknown"], lambda s: s.environment or "unknown"
    )


def source_table(samples: Sequence[Sample]) -> str:
    sources = sorted({s.record.item.source or "unknown" for s in samples})
    return _tally_table(samples, "Source", sources, lambda s: s.record.item.source or "unknown")


def agreement_section(agreement: Mapping[str, Any] | None) -> str:
    if not agreement:
        return "Agreement statistics: not computed for this export (run `maction agreement PROJECT`)."
    ci = agreement.get("alpha_masi_ci")
    alpha = number(agreement.get("alpha_masi"))
    if ci and len(ci) == 2 and None not in ci:
        alpha += f" (95 % bootstrap CI {number(ci[0])} – {number(ci[1])})"
    rows: list[list[object]] = [
        ["items with two annotations", agreement.get("items", "not computed")],
        ["Krippendorff's α (MASI distance)", alpha],
    ]
    rows += [[label, number(agreement.get(key))] for key, label in AGREEMENT_ROWS]
    text = "Over the items with two submitted annotations (the annotators rotate across items):\n\n"
    text += table(["Statistic", "Value"], rows, right=(1,))
    per_action = agreement.get("per_action") or {}
    if per_action:
        keys = ("rate_a", "rate_b", "agreement", "kappa", "ac1")
        action_rows = [
            [a.value, *(number(per_action[a.value].get(k)) for k in keys)]
            if a.value in per_action
            else [a.value, *("not computed" for _ in keys)]
            for a in ACTIONS
        ]
        text += "\n\nPer action (binary: is the action in the annotator's subset?):\n\n" + table(
            ["Action", "rate A", "rate B", "observed agreement", "Cohen's κ", "Gwet's AC1"],
            action_rows,
            right=(1, 2, 3, 4, 5),
        )
        text += "\n\nκ is undefined when both annotators always or never include an action."
    return text


def consensus_section(samples: Sequence[Sample], stats: DatasetStats, excluded_unresolved: int) -> str:
    parts = []
    tiers = stats.consensus_tiers
    if tiers:
        rows = [[tier.value, int(tiers.get(tier.value, 0))] for tier in ConsensusTier]
        parts.append("Consensus tiers over the whole project:\n\n" + table(["Tier", "Items"], rows, right=(1,)))
    else:
        parts.append("Consensus tiers over the whole project: not computed.")
    n = len(samples)
    exported_tiers = Counter(s.record.tier for s in samples)
    rows = [[tier.value, count_percent(exported_tiers[tier], n)] for tier in ConsensusTier]
    parts.append(
        "The final set is the intersection of the two annotations (an action either annotator judged infeasible is "
        "out), ordered by a Borda count of both rankings; `auto` items were accepted without a person, `review` "
        "and `adjudicate` items were decided by an adjudicator. Exported samples by tier:\n\n"
        + table(["Tier", "Samples"], rows, right=(1,))
    )
    decisions = Counter(s.record.decision for s in samples)
    rows = [[kind.value, DECISION_TEXT[kind], decisions[kind]] for kind in DecisionKind if decisions[kind]]
    person = n - decisions[DecisionKind.AUTO]
    parts.append(
        f"How the labels were resolved: {decisions[DecisionKind.AUTO]} automatically, {person} by a person.\n\n"
        + table(["Decision", "Meaning", "Samples"], rows, right=(2,))
    )
    if excluded_unresolved:
        parts.append(
            f"{excluded_unresolved} further item{'s' if excluded_unresolved != 1 else ''} had no final label at "
            "export time and are not included."
        )
    else:
        parts.append("No annotated item was left out for lack of a final label.")
    sequences = {s.record.item.sequence_id for s in samples if s.record.item.sequence_id}
    parts.append(f"Image sources ({len(sequences)} recording sequences):\n\n" + source_table(samples))
    return "\n\n".join(parts)


def annotators_text(samples: Sequence[Sample]) -> str:
    people = sorted({a for s in samples for a in s.annotators})
    per_sample = Counter(len(s.annotators) for s in samples)
    spread = ", ".join(
        f"{count} sample{'s' if count != 1 else ''} with {k}" for k, count in sorted(per_sample.items())
    )
    if not people:
        return "Annotator identities are not recorded for these samples."
    return (
        f"{len(people)} annotators labelled the samples ({people[0]} … {people[-1]}; pseudonymous ids, numbered "
        f"in a fixed order within this export). Annotations per sample: {spread}."
    )


def limitations(samples: Sequence[Sample]) -> list[str]:
    n = len(samples)
    counts = split_counts(samples)
    items = []
    if n < 1000:
        items.append(
            f"Small: {n} samples ({counts['test']} for testing), so per-difficulty test figures have wide "
            "confidence intervals."
        )
    if any("synth" in (s.record.item.source or "").lower() for s in samples):
        items.append("Some or all images are synthetic (procedurally rendered scenes), not real robot footage.")
    items += [
        "Two annotators per image: the labels reflect two people's reading of social norms, which are culture- "
        "and place-specific (the default tie order follows the local traffic side).",
        "Discrete action space: six high-level actions, no speed or trajectory; a deployed robot needs a local "
        "motion planner to execute them.",
        "One frame per sample: motion prediction is made from a single image, without temporal context.",
    ]
    return items


# --------------------------------------------------------------------------------------------------- render


def _usage(config: ProjectConfig, splits: Sequence[str], formats: Sequence[str], system: str | None) -> str:
    parts = []
    if "hf" in formats:
        note = "; the system prompt is the first message" if system is not None else ""
        parts.append(template("usage_hf.md").substitute(system_note=note))
    if "vila" in formats:
        prefix = registry_prefix(config.project.name)
        names = ", ".join(f"`{prefix}_{split}`" for split in splits)
        key_note = ", `system_prompt`" if system is not None else " (no `system_prompt`: the `none` variant)"
        parts.append(
            template("usage_vila.md").substitute(
                registry_names=names, system_key_note=key_note, train_entry=f"{prefix}_{splits[0]}"
            )
        )
    return "\n\n".join(part.strip() for part in parts)


def _system_section(variant: str, requested: str, system: str | None) -> str:
    if system is None:
        return (
            "This export uses the `none` variant: `messages` has no system message and the VILA registry no "
            "`system_prompt` (the paper's setting without MCP)."
        )
    alias = f" (`{requested}`)" if requested != variant else ""
    return (
        f"Variant `{variant}`{alias}, composed from the paper's meta-cognitive prompt (MCP) components; it is the "
        "first message of every `messages` list and the `system_prompt` of each VILA registry entry:\n\n"
        + fenced(system)
    )


def render_card(
    records: Sequence[ResolvedRecord],
    config: ProjectConfig,
    *,
    system_prompt_variant: str = "mcp",
    stats: DatasetStats | None = None,
    excluded_unresolved: int = 0,
    formats: Sequence[str] = ("hf", "vila"),
) -> str:
    """The full README.md text for these records (the same checks as the export; ``ExportError`` otherwise)."""
    try:
        variant = resolve_system_variant(system_prompt_variant)
    except ValueError as e:
        raise ExportError(str(e)) from e
    system = system_prompt(variant)
    questions = questions_of(config.questions)
    samples = build_samples(records, questions, system)
    counts = split_counts(samples)
    splits = [split for split, n in counts.items() if n]
    stats = stats or DatasetStats()
    mean_size = sum(len(s.record.ranking) for s in samples) / len(samples)
    summary = [
        f"**Samples:** {len(samples)} ({', '.join(f'{k} {v}' for k, v in counts.items())})",
        f"**Actions per sample:** {mean_size:.2f} on average (1–6)",
        f"**System prompt variant:** `{variant}`",
        "**Formats:** " + ", ".join(FORMAT_TEXT[f] for f in formats),
        f"**License:** `{config.project.license}`",
    ]
    traffic = config.protocol.traffic_side
    order = " > ".join(a.value for a in default_tie_order(traffic))
    sources = sorted({s.record.item.source for s in samples if s.record.item.source})
    license_text = f"The annotations are released under `{config.project.license}`."
    if sources:
        license_text += (
            f" Image sources: {', '.join(sources)}; images taken from existing datasets remain subject to those "
            "datasets' terms of use."
        )
    values = {
        "yaml_header": card_header(config, len(samples), splits, formats),
        "pretty_name": config.project.name,
        "summary_list": bullets(summary),
        "split_table": split_table(samples),
        "fields_table": fields_table(hf_features()),
        "question_1": fenced(questions[0]),
        "question_2": fenced(questions[1]),
        "question_3": fenced(questions[2]),
        "system_prompt_section": _system_section(variant, system_prompt_variant, system),
        "action_table": action_table(samples),
        "action_split_table": action_split_table(samples),
        "set_size_table": set_size_table(samples),
        "min_route_options": config.difficulty.min_route_options,
        "min_influential_pedestrians": config.difficulty.min_influential_pedestrians,
        "obstacle_levels": " or ".join(f"`{v}`" for v in config.difficulty.obstacle_levels),
        "difficulty_table": difficulty_table(samples),
        "environment_table": environment_table(samples),
        "tie_order_text": f"`{traffic.value}` ({order})",
        "annotators_text": annotators_text(samples),
        "agreement_section": agreement_section(stats.agreement),
        "consensus_section": consensus_section(samples, stats, excluded_unresolved),
        "usage_section": _usage(config, splits, formats, system),
        "limitations_list": bullets(limitations(samples)),
        "license_text": license_text,
    }
    return template("dataset_card.md").substitute(values)

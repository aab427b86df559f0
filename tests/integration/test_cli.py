"""The ``maction`` command end to end: real files, a real SQLite project, real subprocesses."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from curation.cli import cli

MACTION = [sys.executable, "-m", "curation.cli"]


def run(*args: str, input: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*MACTION, *args], capture_output=True, text=True, input=input, timeout=300)


@pytest.fixture(scope="module")
def scenes(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("scenes")
    result = CliRunner().invoke(
        cli, ["synth", str(out), "--n", "50", "--seed", "1", "--annotations", str(out / "ann.jsonl")]
    )
    assert result.exit_code == 0, result.output
    return out


def test_pipeline_gives_50_items_with_two_annotations(scenes, tmp_path):
    project = tmp_path / "p"
    assert run("init", str(project)).returncode == 0
    ingest = run("ingest", str(project), str(scenes), "--metadata", str(scenes / "metadata.csv"))
    assert ingest.returncode == 0, ingest.stderr
    assert "ingested 50, duplicates 0, rejected 0" in ingest.stdout
    imported = run("import-annotations", str(project), str(scenes / "ann.jsonl"))
    assert imported.returncode == 0, imported.stderr
    status = json.loads(run("status", str(project), "--json").stdout)
    assert status["items"] == 50
    assert status["annotations"] == 100
    assert status["by_count"] == {"0": 0, "1": 0, "2": 50}
    assert status["by_status"]["submitted"] == 100
    assert status["annotators"] == {"sim_annotator_a": 50, "sim_annotator_b": 50}
    # idempotent re-runs
    again = run("ingest", str(project), str(scenes), "--metadata", str(scenes / "metadata.csv"))
    assert "ingested 0, duplicates 50, rejected 0" in again.stdout
    reimport = run("import-annotations", str(project), str(scenes / "ann.jsonl"))
    assert "imported 0, unchanged 100, failed 0" in reimport.stdout


def test_eight_concurrent_imports_store_every_line_exactly_once(scenes, tmp_path):
    project = tmp_path / "p"
    assert run("init", str(project)).returncode == 0
    run("ingest", str(project), str(scenes), "--metadata", str(scenes / "metadata.csv"))
    lines = (scenes / "ann.jsonl").read_text().splitlines()
    files = []
    for k in range(8):  # eight annotators, each importing its own copy of annotator a's 50 lines
        rows = [json.loads(line) for line in lines if '"sim_annotator_a"' in line]
        for row in rows:
            row["annotator"] = f"worker{k}"
        path = tmp_path / f"part{k}.jsonl"
        path.write_text("\n".join(json.dumps(r) for r in rows) + "\n")
        files.append(path)
    # overlap 8 so that every line can be stored
    toml = project / "maction.toml"
    toml.write_text(toml.read_text().replace("overlap = 2", "overlap = 8"))
    procs = [
        subprocess.Popen(
            [*MACTION, "import-annotations", str(project), str(f)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for f in files
    ]
    outputs = [p.communicate(timeout=300) for p in procs]
    for proc, (out, err) in zip(procs, outputs, strict=True):
        assert proc.returncode == 0, err
        assert "locked" not in err
        assert "imported 50, unchanged 0, failed 0" in out
    status = json.loads(run("status", str(project), "--json").stdout)
    assert status["annotations"] == 400
    assert status["annotators"] == {f"worker{k}": 50 for k in range(8)}


def test_import_reports_bad_lines_by_number_and_keeps_good_ones(scenes, tmp_path):
    project = tmp_path / "p"
    run("init", str(project))
    run(
        "ingest",
        str(project),
        str(scenes / "images" / "scene_00001.jpg"),
        str(scenes / "images" / "scene_00002.jpg"),
    )
    good = {
        "annotator": "ann",
        "file_name": "scene_00001.jpg",
        "ranking": "1.Move forward 2.Stop",
        "scene_description": "walkway",
        "motion_prediction": "nobody moves",
    }
    lines = [
        json.dumps(good),
        "{not json",
        json.dumps(good | {"file_name": "scene_00002.jpg", "ranking": "1.Fly"}),
        json.dumps(good | {"file_name": "nope.jpg"}),
        json.dumps(good | {"file_name": "scene_00002.jpg", "scene_description": "  "}),
        json.dumps(good | {"file_name": "scene_00002.jpg", "route_options": 0}),
    ]
    (tmp_path / "a.jsonl").write_text("\n".join(lines) + "\n")
    result = run("import-annotations", str(project), str(tmp_path / "a.jsonl"))
    assert result.returncode == 1
    errors = result.stderr.strip().splitlines()
    assert [e.split(":")[1] for e in errors] == ["2", "3", "4", "5", "6"]
    assert "invalid JSON" in errors[0]
    assert "unknown phrase 'fly'" in errors[1]
    assert "no item with file_name 'nope.jpg'" in errors[2]
    assert "scene_description" in errors[3]
    assert "route_options" in errors[4]
    status = json.loads(run("status", str(project), "--json").stdout)
    assert status["annotations"] == 1  # only the good line; nothing from the failed ones
    assert status["by_status"] == {"draft": 0, "submitted": 1, "skipped": 0}


def test_ingest_exit_code_and_reasons(tmp_path):
    from tests.fixtures.nasty_images import make_nasty_images

    make_nasty_images(tmp_path / "nasty")
    run("init", str(tmp_path / "p"))
    result = run("ingest", str(tmp_path / "p"), str(tmp_path / "nasty"), "--json")
    assert result.returncode == 1
    report = json.loads(result.stdout)
    assert report["ingested"] == 8 and report["duplicates"] == 1
    assert {Path(r["path"]).name for r in report["rejected"]} >= {"truncated.jpg", "bomb.png", "zero_bytes.jpg"}


def test_users_cli_reads_password_from_stdin_and_never_echoes(tmp_path):
    project = tmp_path / "p"
    run("init", str(project))
    added = run(
        "users",
        "add",
        str(project),
        "alice",
        "--role",
        "annotator,adjudicator",
        "--password-stdin",
        input="hunter22\n",
    )
    assert added.returncode == 0, added.stderr
    assert "hunter22" not in added.stdout + added.stderr
    listed = json.loads(run("users", "list", str(project), "--json").stdout)
    assert listed == [{"name": "alice", "roles": ["adjudicator", "annotator"], "can_log_in": True}]
    no_tty = run("users", "add", str(project), "bob", "--role", "annotator", input="")
    assert no_tty.returncode != 0 and "--password-stdin" in no_tty.stderr
    assert run("users", "passwd", str(project), "alice", "--password-stdin", input="new-pass\n").returncode == 0
    removed = run("users", "remove", str(project), "alice")
    assert removed.returncode == 0
    assert json.loads(run("users", "list", str(project), "--json").stdout) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["status", "{tmp}/nowhere"], "is not a maction project"),
        (["users", "add", "{project}", "x", "--role", "boss", "--no-password"], "unknown role 'boss'"),
        (["init", "{project}"], "already holds a project"),
        (["ingest", "{project}", "{tmp}", "--metadata", "{tmp}/missing.csv"], "cannot read metadata file"),
        (["split", "{project}"], "no resolved items"),
    ],
)
def test_user_mistakes_give_one_line_and_nonzero_exit(tmp_path, args, message):
    project = tmp_path / "p"
    run("init", str(project))
    result = run(*[a.format(tmp=tmp_path, project=project) for a in args])
    assert result.returncode != 0
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "Traceback" not in result.stderr


def test_every_command_has_help_with_an_example():
    runner = CliRunner()
    for name, command in cli.commands.items():
        subcommands = getattr(command, "commands", None) or {name: command}
        for sub_name, sub in subcommands.items():
            args = [name, sub_name] if sub is not command else [name]
            result = runner.invoke(cli, [*args, "--help"])
            assert result.exit_code == 0, args
            assert "Example" in result.output, f"maction {' '.join(args)} --help has no example"


def test_console_script_is_installed():
    exe = shutil.which("maction")
    if exe is None and os.environ.get("CI") == "true":
        pytest.fail("the maction console script is not on PATH")
    if exe is None:
        pytest.skip("maction is not installed in this environment")
    assert subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.startswith("maction")


def test_agreement_json_keys_and_report(scenes, tmp_path):
    project = tmp_path / "p"
    run("init", str(project))
    run("ingest", str(project), str(scenes), "--metadata", str(scenes / "metadata.csv"))
    run("import-annotations", str(project), str(scenes / "ann.jsonl"))
    result = run("agreement", str(project), "--json", "--report", str(tmp_path / "report"), "--bootstrap", "200")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    spec_keys = {
        "items",
        "alpha_masi",
        "alpha_masi_ci",
        "alpha_jaccard",
        "alpha_exact",
        "exact_set",
        "exact_ranking",
        "top1_agreement",
        "top1_kappa",
        "mean_jaccard",
        "mean_kendall",
        "per_action",
    }
    assert spec_keys <= set(data)
    assert data["items"] == 50
    lo, hi = data["alpha_masi_ci"]
    assert lo <= data["alpha_masi"] <= hi
    assert set(data["per_action"]) == {
        "Move forward",
        "Move forward-left",
        "Move forward-right",
        "Turn left",
        "Turn right",
        "Stop",
    }
    assert all(set(v) == {"rate_a", "rate_b", "agreement", "kappa", "ac1"} for v in data["per_action"].values())
    from PIL import Image

    report = tmp_path / "report"
    for name in ("per_action_kappa.png", "cooccurrence.png", "set_sizes.png"):
        with Image.open(report / name) as picture:
            assert picture.format == "PNG"
    assert "Krippendorff" in (report / "index.html").read_text()
    rows = (report / "per_action.csv").read_text().splitlines()
    assert rows[0] == "action,rate_a,rate_b,agreement,kappa,ac1" and len(rows) == 7
    text = run("agreement", str(project), "--bootstrap", "0").stdout
    assert "Krippendorff α (MASI)" in text and "Move forward-right" in text

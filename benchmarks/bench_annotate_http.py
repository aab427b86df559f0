"""Benchmark: "submit and load the next item" through the real app over HTTP, against the same operation as
direct library calls, on a project of many items with several annotators working at once.

    python benchmarks/bench_annotate_http.py [--items 10000] [--annotators 4] [--rounds 40]

The project holds a few real synthetic scenes (ingested) plus fake item rows that point at copies of those
images, so setting up 10,000 items takes seconds. The server runs in its own process (``app.server.serve``);
each annotator is an HTTP client that logs in and drives Gradio's queue exactly as the page does. Printed:
median and p95 per operation for the HTTP round trip, the server's processing time (queue "process starts" to
"process completed"), and the library baseline measured in the same run, with the ratios.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from app.client import AppClient  # noqa: E402
from curation import assignment  # noqa: E402
from curation.ingest import ingest  # noqa: E402
from curation.project import Project  # noqa: E402
from curation.storage import items as item_rows  # noqa: E402
from curation.synth import synthesize  # noqa: E402
from curation.users import add_user  # noqa: E402
from schemas.annotation import Item  # noqa: E402

PASSWORD = "benchmark password"
JUDGEMENTS = ["comfortable", "comfortable", "uncomfortable", "excluded", "comfortable", "excluded"]


def build_project(root: Path, n_items: int, annotators: int) -> Path:
    """A few real scenes plus fake rows pointing at their media, and the benchmark's users."""
    scenes = root / "scenes"
    synthesize(scenes, 8, seed=1)
    project = Project.init(root / "proj")
    ingest(project, [scenes / "images"], metadata=scenes / "metadata.csv")
    with project.db.read() as conn:
        real = item_rows.list_items(conn)
    fake: list[Item] = []
    for index in range(max(0, n_items - len(real))):
        source = real[index % len(real)]
        sha = hashlib.sha256(f"bench-{index}".encode()).hexdigest()
        fake.append(
            source.model_copy(update={"id": sha[:16], "sha256": sha, "file_name": f"bench_{index:05d}.jpg"})
        )
    with project.db.write() as conn:
        for start in range(0, len(fake), 1000):
            item_rows.insert_items(conn, fake[start : start + 1000])
    for k in range(1, annotators + 1):
        add_user(project, f"http{k}", ["annotator"], PASSWORD)
        add_user(project, f"lib{k}", ["annotator"], PASSWORD)
    project.close()
    return root / "proj"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(project_dir: Path, scratch: Path) -> tuple[subprocess.Popen[bytes], str]:
    port = free_port()
    code = "import sys; from pathlib import Path; from app.server import serve; serve(Path(sys.argv[1]), port=int(sys.argv[2]))"
    env = os.environ | {"GRADIO_TEMP_DIR": str(scratch / "gradio"), "GRADIO_ANALYTICS_ENABLED": "False"}
    log = open(scratch / "server.log", "wb")  # noqa: SIM115 - closed by the caller via the process
    process = subprocess.Popen(
        [sys.executable, "-c", code, str(project_dir), str(port)], cwd=REPO, env=env, stdout=log, stderr=log
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise SystemExit(f"the server exited: see {scratch / 'server.log'}")
        try:
            if httpx.get(url + "/", timeout=2).status_code == 200:
                return process, url
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    process.terminate()
    raise SystemExit("the server did not start")


def form_changes(name: str, round_: int) -> dict[str, object]:
    changes: dict[str, object] = {f"mx-j-{i}": j for i, j in enumerate(JUDGEMENTS)}
    changes |= {"mx-desc": f"{name} scene {round_}", "mx-motion": f"{name} motion {round_}"}
    return changes


def in_parallel(workers: int, work: Callable[[int], list[tuple[float, float]]]) -> list[tuple[float, float]]:
    results: list[list[tuple[float, float]]] = [[] for _ in range(workers)]
    errors: list[BaseException] = []

    def run(k: int) -> None:
        try:
            results[k] = work(k)
        except BaseException as e:  # reported after the join
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(workers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return [sample for samples in results for sample in samples]


def http_worker(url: str, rounds: int) -> Callable[[int], list[tuple[float, float]]]:
    def work(k: int) -> list[tuple[float, float]]:
        name = f"http{k + 1}"
        samples = []
        with AppClient(url) as client:
            client.login(name, PASSWORD)
            client.run("on_load")
            for round_ in range(rounds + 1):
                client.run("submit", form_changes(name, round_))
                if "Saved: submitted" not in str(client.value("mx-message")):
                    raise RuntimeError(f"submission failed: {client.value('mx-message')}")
                timing = client.last_timing
                assert timing is not None
                if round_:  # the first round warms caches and connections
                    samples.append((timing.total, timing.processing))
        return samples

    return work


def library_worker(project_dir: Path, rounds: int) -> Callable[[int], list[tuple[float, float]]]:
    def work(k: int) -> list[tuple[float, float]]:
        name = f"lib{k + 1}"
        samples = []
        with Project.open(project_dir) as project:
            work_item = assignment.next_item_for(project, name)
            for round_ in range(rounds + 1):
                assert work_item is not None
                started = time.perf_counter()
                submission = assignment.build_submission(
                    {
                        "scene_description": f"{name} scene {round_}",
                        "motion_prediction": f"{name} motion {round_}",
                        "judgements": dict(zip(_ACTIONS, JUDGEMENTS, strict=True)),
                    }
                )
                assignment.submit(project, name, work_item.item.id, submission)
                work_item = assignment.next_item_for(project, name)
                assignment.progress_for(project, name)
                elapsed = time.perf_counter() - started
                if round_:
                    samples.append((elapsed, elapsed))
        return samples

    return work


_ACTIONS = ["Move forward", "Move forward-left", "Move forward-right", "Turn left", "Turn right", "Stop"]


def summary(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return statistics.median(ordered) * 1000, p95 * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--items", type=int, default=10_000, help="items in the project (default 10000)")
    parser.add_argument("--annotators", type=int, default=4, help="concurrent annotators (default 4)")
    parser.add_argument("--rounds", type=int, default=40, help="submissions per annotator (default 40)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="maction-bench-") as scratch:
        root = Path(scratch)
        started = time.perf_counter()
        project_dir = build_project(root, args.items, args.annotators)
        print(
            f"project: {args.items} items, {args.annotators} annotators ({time.perf_counter() - started:.1f} s setup)"
        )

        process, url = start_server(project_dir, root)
        try:
            began = time.perf_counter()
            http = in_parallel(args.annotators, http_worker(url, args.rounds))
            http_wall = time.perf_counter() - began
        finally:
            process.terminate()
            process.wait(timeout=30)
        began = time.perf_counter()
        library = in_parallel(args.annotators, library_worker(project_dir, args.rounds))
        library_wall = time.perf_counter() - began

    total = summary([t for t, _ in http])
    processing = summary([p for _, p in http])
    base = summary([t for t, _ in library])
    n = len(http)
    # Throughput counts every operation of the run (warm-up rounds included) per second of wall time.
    ops = args.annotators * (args.rounds + 1)
    rate_http, rate_library = ops / http_wall, ops / library_wall
    print(f"\nsubmit + load next item, {args.annotators} annotators at once, {n} timed operations each way")
    print(f"{'':34}{'median ms':>10}{'p95 ms':>10}{'ratio':>8}")
    rows = [
        ("library calls (baseline)", base),
        ("HTTP: server processing", processing),
        ("HTTP: round trip (queue + SSE)", total),
    ]
    for label, (median, p95) in rows:
        print(f"{label:34}{median:10.1f}{p95:10.1f}{median / base[0]:8.2f}")
    print(
        f"throughput: library {rate_library:.1f} ops/s, HTTP {rate_http:.1f} ops/s (ratio {rate_library / rate_http:.2f})"
    )


if __name__ == "__main__":
    main()

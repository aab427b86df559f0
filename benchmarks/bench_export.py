"""Export throughput and memory on synthetic items, against the physical floor of copying the same files.

    python benchmarks/bench_export.py [--items 10000]

Builds a project with N distinct ~60 KB 640x480 JPEGs (a few generated scenes, each file made unique by a JPEG
comment so every item has its own content hash and its own file), then measures in the same run:

- copy floor: ``shutil.copyfile`` of every media file into a fresh directory (what any export must at least do);
- encode floor: ``encode_for_export`` on every file (the validation decode every export performs);
- the export (``hf`` + ``vila``) in a child process, sampling its resident memory during the export, to show
  that image bytes are streamed rather than held.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def scene_jpegs(count: int, seed: int = 7) -> list[bytes]:
    """Camera-like 640x480 JPEGs of about 60 KB: gradients, sensor noise and a few block 'pedestrians'."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:480, 0:640].astype(np.float32)
    scenes = []
    for _ in range(count):
        tint = rng.uniform(0.6, 1.2, 3)
        base = np.stack([x / 640 * 180 + 40, y / 480 * 120 + 60, (x + y) / 1120 * 200], -1) * tint
        base += rng.normal(0, 8.5, base.shape)
        image = Image.fromarray(np.clip(base, 0, 255).astype(np.uint8))
        draw = ImageDraw.Draw(image)
        for _ in range(12):
            x0, y0 = int(rng.integers(0, 600)), int(rng.integers(100, 440))
            box = [x0, y0, x0 + int(rng.integers(10, 60)), y0 + int(rng.integers(30, 120))]
            draw.rectangle(box, fill=tuple(int(v) for v in rng.integers(0, 255, 3)))
        buffer = io.BytesIO()
        image.save(buffer, "JPEG", quality=85)
        scenes.append(buffer.getvalue())
    return scenes


def unique_jpeg(scene: bytes, index: int) -> bytes:
    """The same pixels with a COM segment right after SOI: distinct bytes, still a plain JPEG."""
    payload = f"maction benchmark item {index}".encode()
    return scene[:2] + b"\xff\xfe" + (len(payload) + 2).to_bytes(2, "big") + payload + scene[2:]


def build_project(root: Path, n_items: int) -> Path:
    """A project with ``n_items`` media files and their resolved records (JSON lines next to it)."""
    import hashlib

    from curation.project import Project
    from schemas import Action, Item, Ranking, SceneAttributes
    from schemas.records import ConsensusTier, DecisionKind, ResolvedRecord

    rankings = [
        (Action.MOVE_FORWARD, Action.MOVE_FORWARD_RIGHT, Action.STOP),
        (Action.TURN_LEFT, Action.STOP),
        (Action.MOVE_FORWARD_LEFT,),
        (Action.MOVE_FORWARD, Action.MOVE_FORWARD_LEFT, Action.MOVE_FORWARD_RIGHT, Action.TURN_RIGHT),
    ]
    scenes = scene_jpegs(8)
    records_file = root / "records.jsonl"
    with Project.init(root / "project") as project, records_file.open("w", encoding="utf-8") as out:
        for i in range(n_items):
            data = unique_jpeg(scenes[i % len(scenes)], i)
            sha = hashlib.sha256(data).hexdigest()
            media_path = f"{sha[:2]}/{sha}.jpg"
            target = project.media_dir / media_path
            target.parent.mkdir(exist_ok=True)
            target.write_bytes(data)
            item = Item(
                id=sha[:16],
                sha256=sha,
                file_name=f"frame_{i:06d}.jpg",
                media_path=media_path,
                width=640,
                height=480,
                source="synthetic",
                sequence_id=f"seq_{i // 20:04d}",
                frame_index=i % 20,
                position=i,
            )
            record = ResolvedRecord(
                item=item,
                ranking=Ranking.of(rankings[i % len(rankings)]),
                scene_description="Two pedestrians walk ahead on the left; the right side of the corridor is free.",
                motion_prediction="They keep walking away from the robot and will not cross its path.",
                attributes=SceneAttributes(
                    environment="outdoor", route_options=1 + i % 3, influential_pedestrians=i % 4
                ),
                tier=ConsensusTier.AUTO,
                decision=DecisionKind.AUTO,
                annotators=(f"person {i % 5}", f"person {(i + 1) % 5}"),
                difficulty=("easy", "medium", "difficult")[i % 3],
                split="test" if i % 10 == 0 else "train",
            )
            out.write(record.model_dump_json() + "\n")
    return records_file


def resident_bytes() -> int:
    """Current resident set size (Linux ``/proc``); elsewhere the peak so far, which only over-reports."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        scale = 1 if sys.platform == "darwin" else 1024  # ru_maxrss is bytes on macOS, KiB on Linux
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


class PeakSampler(threading.Thread):
    """Samples the resident set every few milliseconds; ``peak`` is the highest value seen."""

    def __init__(self, interval: float = 0.005) -> None:
        super().__init__(daemon=True)
        self.interval = interval
        self.peak = resident_bytes()
        self._stop_event = threading.Event()

    def run(self) -> None:
        while not self._stop_event.wait(self.interval):
            self.peak = max(self.peak, resident_bytes())

    def stop(self) -> int:
        self._stop_event.set()
        self.join()
        return max(self.peak, resident_bytes())


def child_export(root: Path, out: Path) -> None:
    """Run in a fresh process: export, print seconds and the resident-memory growth during the export."""
    from curation.export import export_dataset
    from curation.project import Project
    from schemas.records import ResolvedRecord

    records = [
        ResolvedRecord.model_validate_json(line) for line in (root / "records.jsonl").open(encoding="utf-8")
    ]
    with Project.open(root / "project") as project:
        baseline = resident_bytes()
        sampler = PeakSampler()
        sampler.start()
        start = time.perf_counter()
        report = export_dataset(records, project, out)
        seconds = time.perf_counter() - start
        peak = sampler.stop()
    result = {
        "seconds": seconds,
        "baseline_mb": baseline / 1e6,
        "peak_mb": peak / 1e6,
        "growth_mb": (peak - baseline) / 1e6,
        "bytes": report.bytes_written,
    }
    print(json.dumps(result))


def timed(label: str, work: object) -> float:
    start = time.perf_counter()
    work()  # type: ignore[operator]
    seconds = time.perf_counter() - start
    print(f"  {label:<28} {seconds:8.2f} s")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--items", type=int, default=10_000, help="number of distinct items (default 10000)")
    parser.add_argument("--child", nargs=2, metavar=("ROOT", "OUT"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child_export(Path(args.child[0]), Path(args.child[1]))
        return

    from curation.images import encode_for_export

    with tempfile.TemporaryDirectory(prefix="maction-bench-") as tmp:
        root = Path(tmp)
        print(f"building a project with {args.items} distinct images ...")
        build_project(root, args.items)
        media = sorted(p for p in (root / "project" / "media").rglob("*.jpg"))
        image_mb = sum(p.stat().st_size for p in media) / 1e6
        print(f"  {len(media)} files, {image_mb:.0f} MB of JPEG ({image_mb * 1e3 / len(media):.0f} KB each)")

        copy_dir = root / "copy"
        copy_dir.mkdir()
        copy_s = timed("copy floor (copyfile)", lambda: [shutil.copyfile(p, copy_dir / p.name) for p in media])
        shutil.rmtree(copy_dir)
        encode_s = timed("encode_for_export only", lambda: [encode_for_export(p) for p in media])

        out = root / "export"
        child = subprocess.run(
            [sys.executable, __file__, "--child", str(root), str(out)], capture_output=True, text=True, check=True
        )
        result = json.loads(child.stdout.strip().splitlines()[-1])
        export_s = result["seconds"]
        print(f"  {'export (hf + vila)':<28} {export_s:8.2f} s")
        print()
        print(f"items/s (export):       {args.items / export_s:10.0f}")
        print(f"items/s (copy floor):   {args.items / copy_s:10.0f}")
        print(f"export / copy floor:    {export_s / copy_s:10.1f} x")
        print(f"export / encode floor:  {export_s / encode_s:10.2f} x")
        print(
            f"peak RSS during export: {result['peak_mb']:10.0f} MB  (+{result['growth_mb']:.0f} MB over the "
            f"{result['baseline_mb']:.0f} MB after loading the records; images: {image_mb:.0f} MB)"
        )
        print(f"written:                {result['bytes'] / 1e6:10.0f} MB  (images twice: parquet + vila)")


if __name__ == "__main__":
    main()

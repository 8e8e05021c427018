"""Re-derive a sortie folder from its recorded telemetry with today's code, and compare.

    python tests/rederive.py [SORTIE]          # default sorties/example; prints the comparison
    python tests/rederive.py SORTIE --write    # replace SORTIE's derived files with the new ones
    python tests/rederive.py SORTIE --json     # the comparison as JSON (tests/test_rederive.py)

A stand-in flight is not time-identical when flown again (the recording starts on the
director's clock, the stand-in sends on its own), so "the example sortie is byte-identical"
is checked by replay instead: the folder is copied without what the cycle derives (every
card.yaml and debrief.yaml, model/, plans/, events.jsonl), and the cycle functions the CLI
runs (`ftplan update`, `fit-baseline`, `plan`, in the sortie's order, on the sortie's own
config.yaml snapshot) re-derive them from the recorded telemetry.csv and recording.yaml. Each
derived file is then compared byte for byte with the original; a file that differs is
described by the keys (YAML / JSON) or arrays (NPZ) that differ. tests/test_rederive.py asserts
that only the differences the formats explain remain.
"""

from __future__ import annotations

import io
import json
import shutil
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

RECORDED = ("telemetry.csv", "recording.yaml")  # what the flight wrote: kept as it is
UNTIMED = {"fit_seconds", "fitted", "wall_time_s", "acquisition_time_s", "plan_wall_s", "wall_s"}


@dataclass
class FileDiff:
    path: str  # relative to the sortie folder
    added: list[str] = field(default_factory=list)  # keys only the re-derived file has
    removed: list[str] = field(default_factory=list)  # keys only the original has
    changed: list[str] = field(default_factory=list)  # keys in both with other values
    rel: float = 0.0  # largest relative change of a changed number (clock readings left out)
    missing: bool = False  # not re-derived at all
    extra: bool = False  # re-derived, not in the original

    def only_timing(self) -> bool:
        return not (self.added or self.removed or self.missing or self.extra) and not any(
            _timeless(k) for k in self.changed
        )

    def line(self) -> str:
        if self.missing or self.extra:
            return f"{self.path}: {'not re-derived' if self.missing else 'new file'}"
        bits = [
            f"{what} {', '.join(keys)}"
            for what, keys in (("+", self.added), ("-", self.removed), ("~", self.changed))
            if keys
        ]
        size = f" (numbers within {self.rel:.0e} relative)" if self.rel else ""
        return f"{self.path}: " + "; ".join(bits) + size


def rederive(original: Path, work: Path) -> Path:
    """Copy `original` to `work` and re-derive its cards, debriefs, model and plans.

    With one BLAS thread, as `ftplan campaign` flies (and flew the example): OpenBLAS sums in
    another order with two threads, which moves U, J_acq and dU by ~1e-13 relative."""
    import ftplan.cycle  # noqa: F401 - scipy's BLAS must be loaded for the limit to reach it
    from ftplan.core.threads import one_blas_thread

    with one_blas_thread():
        return _rederive(original, work)


def _rederive(original: Path, work: Path) -> Path:
    from ftplan import cycle
    from ftplan.sortie.folder import Phase, Sortie

    shutil.rmtree(work, ignore_errors=True)
    stash = work.parent / f"{work.name}.recorded"
    shutil.rmtree(stash, ignore_errors=True)
    shutil.copytree(original, work)
    for name in ("model", "plans"):
        shutil.rmtree(work / name, ignore_errors=True)
    log = (work / "events.jsonl").read_text().splitlines()
    (work / "events.jsonl").write_text(log[0] + "\n")  # "created" only: the rest is the cycle's
    slots = sorted(p for p in (work / "maneuvers").iterdir() if p.is_dir())
    for slot in slots:  # the flights aside; the slot folders go, as before the first card
        (stash / slot.name).mkdir(parents=True)
        for name in RECORDED:
            if (slot / name).exists():
                shutil.move(slot / name, stash / slot.name / name)
        shutil.rmtree(slot)
    sortie = Sortie.load(work)
    for slot in slots:
        if sortie.phase is Phase.FIT_BASELINE:
            cycle.fit_baseline(sortie)
        card = cycle.plan(sortie) if sortie.phase is Phase.PLAN else cycle.next_card(sortie)
        flown = yaml.safe_load((original / "maneuvers" / slot.name / "card.yaml").read_text())
        if card is None or card.maneuver.to_dict() != flown["maneuver"]:
            got = None if card is None else card.maneuver.to_dict()
            raise SystemExit(f"{slot.name}: today's code chose {got}, the flight was {flown}")
        for name in RECORDED:  # the recording of the card just written
            if (stash / slot.name / name).exists():
                shutil.copy2(stash / slot.name / name, slot / name)
        cycle.update(sortie)
    shutil.rmtree(stash)
    return work


def _flat(obj: object, prefix: str = "") -> Iterator[tuple[str, object]]:
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _flat(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list) and obj and all(isinstance(v, dict) for v in obj):
        for i, v in enumerate(obj):
            yield from _flat(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def _load(path: Path) -> dict[str, object]:
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    text = path.read_text()
    data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    return dict(_flat(data))


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def _timeless(key: str) -> bool:
    return key.rsplit(".", 1)[-1] not in UNTIMED and not key.endswith("wall_s")


def _rel(a: object, b: object) -> float:
    """Largest |a - b| / max(|a|, |b|) over numbers; inf for text or shapes that differ."""
    try:
        x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return float("inf")
    if x.shape != y.shape:
        return float("inf")
    scale = np.maximum(np.abs(x), np.abs(y))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(scale > 0, np.abs(x - y) / scale, 0.0)
    return float(np.nanmax(r)) if r.size else 0.0


def _collapse(keys: list[str]) -> list[str]:
    """candidates[0].x ... candidates[135].x -> candidates[*].x (one entry per shape)."""
    import re

    out: list[str] = []
    for k in keys:
        k = re.sub(r"\[\d+\]", "[*]", k)
        if k not in out:
            out.append(k)
    return out


def compare(original: Path, derived: Path) -> tuple[list[str], list[FileDiff]]:
    """(files byte-identical, files that differ) over every derived file of either folder."""

    def derived_files(root: Path) -> set[str]:
        files = {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}
        return {f for f in files if Path(f).name not in RECORDED and f != ".ftplan.lock"}

    a, b = derived_files(original), derived_files(derived)
    same, diffs = [], []
    for rel in sorted(a | b):
        pa, pb = original / rel, derived / rel
        if rel not in b or rel not in a:
            diffs.append(FileDiff(rel, missing=rel not in b, extra=rel not in a))
            continue
        if pa.read_bytes() == pb.read_bytes():
            same.append(rel)
            continue
        if rel == "events.jsonl":  # the cycle's events (the flight's are not re-derived)
            ea, eb = _events(pa), _events(pb)
            da = {f"[{i}].{k}": v for i, e in enumerate(ea) for k, v in e.items()}
            db = {f"[{i}].{k}": v for i, e in enumerate(eb) for k, v in e.items()}
        else:
            da, db = _load(pa), _load(pb)
        d = FileDiff(rel)
        d.added = _collapse([k for k in db if k not in da])
        d.removed = _collapse([k for k in da if k not in db])
        changed = [k for k in da if k in db and not _same(da[k], db[k])]
        d.changed = _collapse(changed)
        d.rel = max((_rel(da[k], db[k]) for k in changed if _timeless(k)), default=0.0)
        diffs.append(d)
    return same, diffs


CYCLE_EVENTS = {"created", "card", "updated", "fit_baseline", "planned"}


def _events(path: Path) -> list[dict]:
    """The cycle's events in order, without their time stamps (when, not what)."""
    out = []
    for line in path.read_text().splitlines():
        e = json.loads(line)
        if e.get("event") in CYCLE_EVENTS:
            e.pop("time", None)
            out.append(e)
    return out


def report(original: Path, derived: Path) -> str:
    same, diffs = compare(original, derived)
    buf = io.StringIO()
    print(f"{len(same)} derived files byte-identical, {len(diffs)} differ:", file=buf)
    for d in diffs:
        print(f"  {d.line()}" + ("  (clock readings only)" if d.only_timing() else ""), file=buf)
    return buf.getvalue()


def main(argv: list[str]) -> int:
    write, as_json = "--write" in argv, "--json" in argv
    args = [a for a in argv if a not in ("--write", "--json")]
    original = Path(args[0] if args else Path(__file__).parent.parent / "sorties" / "example")
    with tempfile.TemporaryDirectory() as tmp:
        derived = rederive(original, Path(tmp) / original.name)
        if as_json:  # for tests/test_rederive.py
            same, diffs = compare(original, derived)
            rows = [{**d.__dict__, "only_timing": d.only_timing(), "line": d.line()} for d in diffs]
            print(json.dumps({"same": same, "diffs": rows}))
            return 0
        print(report(original, derived), end="")
        if write:
            for rel in ("model", "plans"):
                shutil.rmtree(original / rel, ignore_errors=True)
                shutil.copytree(derived / rel, original / rel)
            for p in derived.rglob("*"):
                rel = p.relative_to(derived)
                if p.is_file() and p.name not in RECORDED and rel.parts[0] == "maneuvers":
                    shutil.copy2(p, original / rel)
            print(f"{original}: cards, debriefs, model/ and plans/ replaced by the re-derived ones")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    raise SystemExit(main(sys.argv[1:]))

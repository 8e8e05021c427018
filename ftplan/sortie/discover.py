"""Which sortie folders a path names: a sortie folder itself, or a folder of them (a campaign's
OUT). Used by everything that reads many sorties (report, envelope, stability)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ftplan.core.errors import SortieError


def find_sorties(paths: Iterable[str | Path]) -> list[tuple[Path, bool]]:
    """(sortie folder, named directly) for each path: a sortie folder, or a folder of sortie
    folders (a campaign's OUT)."""
    out: list[tuple[Path, bool]] = []
    for p in map(Path, paths):
        if (p / "sortie.yaml").exists():
            out.append((p, True))
        elif p.is_dir():
            found = sorted(q for q in p.iterdir() if (q / "sortie.yaml").exists())
            if not found:
                raise SortieError(f"{p}: neither a sortie folder nor a folder of sorties")
            out.extend((q, False) for q in found)
        else:
            raise SortieError(f"{p}: no such sortie folder")
    return out

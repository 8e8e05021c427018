"""The truth zoo: overlays of the JSBSim F-16's pitch aerodynamics (configs/truths/*.yaml).

A `Truth` changes the stock pitch-moment tables of f16.xml (facts.md section 3) in four ways,
each exact under JSBSim's own table interpolation:
  Cmq        aero/coefficient/Cmq values x cmq_scale (pitch damping);
  Cm_de      aero/coefficient/CmDh(alpha, de) -> CmDh(alpha, 0) + cmde_scale * (CmDh(alpha, de)
             - CmDh(alpha, 0)): the stabilator's effect scaled, its de = 0 column (a breakpoint)
             kept, so bilinear interpolation between the edited points is the scaled surface;
  Cma_M      the Mach increment of Cm_alpha: the stock rows (M, v), or `cma_mach_table` if given,
             become (M + cma_mach_shift, cma_mach_scale * v);
  Cm0        a new function aero/coefficient/Cm0_truth = qbar S cbar cm0_offset in the PITCH axis.
JSBSim reads a function's tables from the aircraft file only (a function's property is
read-only at run time), so an overlay is applied by writing the edited f16.xml into a cache
folder named by the overlay's digest (with links to the stock Systems/ and reset files) and
loading the model from there: the flown aircraft and the truth oracle (sim/truth.py) load the
same file. The nominal truth loads the stock model.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsbsim

from ftplan.core.errors import ConfigError
from ftplan.core.fileio import atomic_write_text, atomic_write_yaml
from ftplan.settings import CONFIG_DIR, build, read_yaml, value_range

MODEL = "f16"
TRUTH_DIR = CONFIG_DIR / "truths"
TRUTH_FILE = "truth.yaml"  # a sortie folder's snapshot of the truth it was flown on
ROLES = ("nominal", "development", "measurement")
_NAME_RE = re.compile(r"^[a-z0-9][a-z0-9.+-]{0,39}$")


@dataclass(frozen=True)
class Truth:
    """One member of the zoo: what the stand-in's pitch aerodynamics are (module docstring)."""

    name: str = "nominal"
    role: str = "nominal"
    description: str = "the stock JSBSim F-16"
    cmq_scale: float = field(default=1.0, metadata=value_range(0.0, 5.0))
    cmde_scale: float = field(default=1.0, metadata=value_range(0.0, 5.0, open_lo=True))
    cm0_offset: float = field(default=0.0, metadata=value_range(-0.1, 0.1))
    cma_mach_shift: float = field(default=0.0, metadata=value_range(-0.3, 0.3))
    cma_mach_scale: float = field(default=1.0, metadata=value_range(0.0, 5.0))
    cma_mach_table: tuple[tuple[float, float], ...] = ()  # (Mach, value) rows; () = stock

    @property
    def aero(self) -> dict[str, Any]:
        """The fields that change the aircraft (name, role and description do not)."""
        d = dataclasses.asdict(self)
        return {k: d[k] for k in d if k not in ("name", "role", "description")}

    @property
    def is_nominal(self) -> bool:
        return self.aero == NOMINAL.aero

    def digest(self) -> str:
        """Content key of the aircraft this truth makes (with the JSBSim version)."""
        text = json.dumps([jsbsim.__version__, self.aero], sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["cma_mach_table"] = [list(r) for r in self.cma_mach_table]
        return d


NOMINAL = Truth()


def _check(t: Truth, file: str) -> Truth:
    if not _NAME_RE.match(t.name):
        raise ConfigError(f"{file}: name: {t.name!r}: use 1-40 of a-z 0-9 . + - (a folder name)")
    if t.role not in ROLES:
        raise ConfigError(f"{file}: role: {t.role!r} is not one of {', '.join(ROLES)}")
    mach = [m for m, _ in t.cma_mach_table]
    if t.cma_mach_table and (
        len(mach) < 2 or any(b <= a for a, b in zip(mach, mach[1:], strict=False))
    ):
        raise ConfigError(f"{file}: cma_mach_table: need >= 2 rows in increasing Mach")
    if t.name == NOMINAL.name and not t.is_nominal:
        raise ConfigError(f"{file}: name: 'nominal' is the stock aircraft; name this overlay")
    return t


def truth_from_mapping(data: Any, file: str | Path) -> Truth:
    """A Truth from a YAML mapping (configs/truths/*.yaml or a sortie's truth.yaml)."""
    return _check(build(Truth, data, file), str(file))


def truth_names() -> list[str]:
    """nominal and the members in configs/truths/."""
    names = sorted(p.stem for p in TRUTH_DIR.glob("*.yaml")) if TRUTH_DIR.is_dir() else []
    return [NOMINAL.name, *[n for n in names if n != NOMINAL.name]]


def load_truth(name: str, option: str = "--truth") -> Truth:
    """A zoo member by name (configs/truths/NAME.yaml; `nominal` is built in)."""
    if name == NOMINAL.name:
        return NOMINAL
    path = TRUTH_DIR / f"{name}.yaml"
    if not _NAME_RE.match(name) or not path.is_file():
        raise ConfigError(
            f"{option}: unknown truth {name!r}: choose from {', '.join(truth_names())}"
        )
    t = truth_from_mapping(read_yaml(path), path)
    if t.name != name:
        raise ConfigError(f"{path}: name: {t.name!r} differs from the file name {name!r}")
    return t


def parse_truths(text: str) -> list[Truth]:
    """--truths: comma-separated zoo members, e.g. nominal,cmq-minus30."""
    names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise ConfigError(f"--truths: none given: choose from {', '.join(truth_names())}")
    return [load_truth(n, "--truths") for n in names]


def write_snapshot(folder: Path, truth: Truth) -> None:
    atomic_write_yaml(folder / TRUTH_FILE, truth.to_dict())


def read_snapshot(folder: Path, name: str) -> Truth:
    """The truth a sortie folder was flown on (sortie.yaml names it; truth.yaml holds it)."""
    if name == NOMINAL.name:
        return NOMINAL
    path = folder / TRUTH_FILE
    if not path.is_file():
        raise ConfigError(f"{path}: missing: sortie.yaml names truth {name!r}")
    t = truth_from_mapping(read_yaml(path), path)
    if t.name != name:
        raise ConfigError(f"{path}: name: {t.name!r} differs from sortie.yaml's truth {name!r}")
    return t


def sortie_truth(sortie: Any) -> Truth:
    """The truth of a Sortie (ftplan.sortie), from its folder."""
    return read_snapshot(Path(sortie.path), sortie.truth_name)


# --------------------------------------------------------------------------- f16.xml overlay


def _stock_dir() -> Path:
    return Path(jsbsim.get_default_root_dir()) / "aircraft" / MODEL


def _function_span(xml: str, name: str) -> tuple[int, int]:
    start = xml.find(f'<function name="{name}">')
    end = xml.find("</function>", start)
    if start < 0 or end < 0:
        raise ConfigError(f"{MODEL}.xml: no function {name}: not the F-16 this overlay knows")
    return start, end


def _table_rows(xml: str, name: str) -> tuple[int, int, list[list[float]]]:
    """(start, end, rows) of the tableData text of function `name`."""
    f0, f1 = _function_span(xml, name)
    m = re.compile(r"<tableData>(.*?)</tableData>", re.S).search(xml, f0, f1)
    if m is None:
        raise ConfigError(f"{MODEL}.xml: {name} has no tableData")
    rows = [[float(v) for v in line.split()] for line in m.group(1).strip().splitlines()]
    return m.start(1), m.end(1), rows


def _rows_text(rows: list[list[float]]) -> str:
    """tableData text: one row a line (a 2-D table's first row holds its column breakpoints)."""
    return (
        "\n"
        + "\n".join("        " + "".join(f"{v:>14.8f}" for v in r) for r in rows)
        + "\n        "
    )


def _replace(xml: str, name: str, rows: list[list[float]]) -> str:
    a, b, _ = _table_rows(xml, name)
    return xml[:a] + _rows_text(rows) + xml[b:]


def cmdh_rows(rows: list[list[float]], scale: float) -> list[list[float]]:
    """CmDh(alpha, de) -> CmDh(alpha, 0) + scale (CmDh(alpha, de) - CmDh(alpha, 0))."""
    header, body = rows[0], rows[1:]
    if 0.0 not in header:
        raise ConfigError(f"{MODEL}.xml: CmDh has no de = 0 column to scale about")
    c0 = header.index(0.0) + 1  # body rows start with alpha
    return [header] + [[r[0], *(r[c0] + scale * (v - r[c0]) for v in r[1:])] for r in body]


def cma_rows(rows: list[list[float]], t: Truth) -> list[list[float]]:
    src = [list(r) for r in t.cma_mach_table] if t.cma_mach_table else rows
    return [[m + t.cma_mach_shift, t.cma_mach_scale * v] for m, v in src]


_CM0_FUNCTION = """   <function name="aero/coefficient/Cm0_truth">
    <description>ftplan truth overlay: constant pitch-moment coefficient increment</description>
    <product>
     <property>aero/qbar-psf</property>
     <property>metrics/Sw-sqft</property>
     <property>metrics/cbarw-ft</property>
     <value>{offset!r}</value>
    </product>
   </function>
"""


def overlay_xml(stock: str, t: Truth) -> str:
    """The stock f16.xml text with the truth's pitch overlay applied (identical for nominal)."""
    xml = stock
    if t.cmq_scale != 1.0:
        _, _, rows = _table_rows(xml, "aero/coefficient/Cmq")
        xml = _replace(xml, "aero/coefficient/Cmq", [[a, t.cmq_scale * v] for a, v in rows])
    if t.cmde_scale != 1.0:
        _, _, rows = _table_rows(xml, "aero/coefficient/CmDh")
        xml = _replace(xml, "aero/coefficient/CmDh", cmdh_rows(rows, t.cmde_scale))
    if t.cma_mach_table or t.cma_mach_shift != 0.0 or t.cma_mach_scale != 1.0:
        _, _, rows = _table_rows(xml, "aero/coefficient/Cma_M")
        xml = _replace(xml, "aero/coefficient/Cma_M", cma_rows(rows, t))
    if t.cm0_offset != 0.0:
        pitch = xml.find('<axis name="PITCH">')
        end = xml.find("</axis>", pitch)
        if pitch < 0 or end < 0:
            raise ConfigError(f"{MODEL}.xml: no PITCH axis")
        line = xml.rfind("\n", pitch, end) + 1  # before the line that closes the axis
        xml = xml[:line] + _CM0_FUNCTION.format(offset=t.cm0_offset) + xml[line:]
    return xml


def aircraft_path(t: Truth) -> Path | None:
    """The folder to load the truth's F-16 from (None: the stock one); written once per digest.

    Each process that needs it may write it (atomic file writes; links made if missing), so
    parallel campaign workers and cluster workers with their own temp folders all work."""
    if t.is_nominal:
        return None
    root = Path(tempfile.gettempdir()) / "ftplan-truths" / t.digest()
    model = root / MODEL
    target = model / f"{MODEL}.xml"
    if target.is_file():
        return root
    stock = _stock_dir()
    model.mkdir(parents=True, exist_ok=True)
    for entry in stock.iterdir():
        if entry.name == target.name:
            continue
        link = model / entry.name
        with contextlib.suppress(FileExistsError):  # another worker made it
            os.symlink(entry, link)
    text = overlay_xml((stock / f"{MODEL}.xml").read_text(), t)
    atomic_write_text(target, text)
    return root

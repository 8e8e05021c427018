"""Program campaigns: many whole programs per policy on the stand-in, in worker processes.

`ftplan campaign OUT --program` flies, for each run r of each (profile, truth, policy), one whole
program into OUT/<profile>-[<truth>-]<policy>-<run>/ (a normal program folder, its sorties in
sorties/NN/) until the spec is met or the sortie limit. Program r has seed SEED + r, so the
policies meet the same pilot noise draws: its sortie NN has seed (SEED + r) * 100 + NN
(program/folder.py) and the stand-in's pilot noise for the k-th card recorded in a sortie
seed * 1000 + k (sources/standin.py's make_standin), the same after a resume.

The program folders are created here, in the parent, before anything flies: the settings and
the spec are snapshotted once (a bad config or spec fails before any worker starts) and a
re-run of the same command on OUT finds them and lets fly_program continue each where it
stopped (program/fly.py). A program is one task of any concurrent.futures.Executor: the
campaign's process pool (campaign/run.py: spawned workers, one BLAS thread) or the Dask
cluster's executor (campaign/cluster.py).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing as mp
import os
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ftplan.campaign.run import SINGLE_THREAD_ENV, child_env
from ftplan.core.errors import ConfigError, FtplanError
from ftplan.core.fileio import atomic_write_text, move_aside
from ftplan.core.threads import one_blas_thread
from ftplan.evaluation.spec import load_spec
from ftplan.program.fly import fly_program
from ftplan.program.folder import PROGRAM_FILE, Program, ProgramError
from ftplan.settings import DEFAULT_PROFILE

if TYPE_CHECKING:
    from ftplan.sim.simconfig import SimConfig
    from ftplan.sim.truths import Truth

Progress = Callable[[int, int, str], None]
DEFAULT_MAX_SORTIES = 10


@dataclass(frozen=True)
class ProgramJob:
    """One program of a campaign: its folder (created by prepare_programs) and its limit."""

    path: str
    policy: str
    seed: int
    max_sorties: int
    profile: str = DEFAULT_PROFILE
    truth: str = "nominal"
    sim: SimConfig | None = None  # the stand-in's configs/sim.yaml, read once in the parent


@dataclass
class ProgramCampaignResult:
    out: Path
    program_dirs: list[Path] = field(default_factory=list)
    failures: list[tuple[str, str]] = field(default_factory=list)
    entries: dict[str, dict[str, Any]] = field(default_factory=dict)  # name -> report entry


def _wanted(
    policy: str,
    profile: str,
    seed: int,
    truth: Truth | None,
    spec_file: str | Path | None,
    config: str | Path | None,
    cards: int | None,
    sortie_fuel_lb: float | None,
    max_sorties: int,
) -> dict[str, Any]:
    return dict(
        policy=policy, profile=profile, seed=seed, truth=truth, spec_file=spec_file,
        config=config, cards=cards, sortie_fuel_lb=sortie_fuel_lb, max_sorties=max_sorties,
    )  # fmt: skip


def _check_kept(program: Program, want: dict[str, Any], new: Program) -> None:
    """A program found in OUT must be the one this command asks for (else a one-line error)."""
    info = program.info
    truth = "nominal" if want["truth"] is None else want["truth"].name
    asked = {"policy": want["policy"], "profile": want["profile"], "seed": want["seed"],
             "truth": truth, "max_sorties": want["max_sorties"],
             # what a fresh folder of these options would hold
             "cards": new.info.cards, "sortie_fuel_lb": new.info.sortie_fuel_lb}  # fmt: skip
    for key, value in asked.items():
        if getattr(info, key) != value:
            raise ProgramError(
                f"{program.path}: flown with {key} {getattr(info, key)!r}, this campaign asks "
                f"for {value!r}; use another OUT or the same options"
            )
    if program.spec.to_dict() != load_spec(want["spec_file"]).to_dict():
        raise ProgramError(
            f"{program.path}: flown to spec {program.spec.name!r}, not the spec file asked for; "
            "use another OUT or the same --spec"
        )


def _prepare_one(path: Path, want: dict[str, Any], scratch: Path) -> None:
    """Create the program folder, or check the one already there (resume)."""
    if (path / PROGRAM_FILE).exists():
        # a throw-away program of the same options tells what cards and budget they give
        probe = Program.create(scratch / path.name, **want)
        _check_kept(Program.load(path), want, probe)
        return
    if (path / "sortie.yaml").exists():  # a sortie campaign's folder of the same name
        raise ProgramError(f"{path}: a sortie, not a program; choose another OUT for --program")
    if path.exists():  # created in part by a killed run (program.yaml is written last)
        move_aside(path)
    Program.create(path, **want)


def prepare_programs(
    out: Path,
    policies: Sequence[str],
    runs: int,
    *,
    seed: int = 0,
    profiles: Sequence[str] = (DEFAULT_PROFILE,),
    truths: Sequence[Truth] | None = None,
    spec_file: str | Path | None = None,
    config: str | Path | None = None,
    cards: int | None = None,
    sortie_fuel_lb: float | None = None,
    max_sorties: int = DEFAULT_MAX_SORTIES,
) -> list[ProgramJob]:
    """Every program's folder and job, run 0 of each cell first (partial results balanced)."""
    import tempfile

    from ftplan.sim.simconfig import load_sim_config

    if not 1 <= max_sorties <= 100:
        raise ConfigError(f"--max-sorties: {max_sorties} is not between 1 and 100")
    load_spec(spec_file)  # a bad spec fails before any folder is written
    sim = load_sim_config()
    members: list[tuple[Truth | None, str]] = [(None, "")]
    if truths is not None:  # with truths given every folder names its truth, nominal too
        members = [(t, f"{t.name}-") for t in truths]
    jobs = []
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ftplan-probe-") as scratch:
        for r in range(runs):
            for truth, ttag in members:
                for profile in profiles:
                    for policy in policies:
                        path = out / f"{profile}-{ttag}{policy}-{r:02d}"
                        want = _wanted(policy, profile, seed + r, truth, spec_file, config,
                                       cards, sortie_fuel_lb, max_sorties)  # fmt: skip
                        _prepare_one(path, want, Path(scratch))
                        name = "nominal" if truth is None else truth.name
                        jobs.append(ProgramJob(str(path), policy, seed + r, max_sorties,
                                               profile, name, sim))  # fmt: skip
    return jobs


def fly_program_job(job: ProgramJob) -> tuple[str, str | None, dict[str, Any] | None]:
    """Worker entry: (folder, None or a one-line error, the program's report entry or None).
    The entry (program/campaign_report.py) is worked out here, in the worker, as the flying
    is: it loads every sortie's model, seconds a sortie. Never raises across processes."""
    from ftplan.program.campaign_report import program_entry

    problem = None
    try:
        # a program already done flies nothing; one stopped mid-sortie resumes there. One
        # os.sync() per sortie (fly_next's deferred_sync)
        fly_program(Program.load(job.path), job.max_sorties, job.sim, deferred_sync=True)
    except FtplanError as e:
        problem = " ".join(str(e).split())
    except Exception as e:  # a bug: keep the traceback in the program folder, report one line
        tb = traceback.format_exc()
        with contextlib.suppress(OSError):
            atomic_write_text(Path(job.path) / "error.txt", tb)
        problem = f"{e.__class__.__name__}: {e} (traceback in {job.path}/error.txt)"
    try:
        with one_blas_thread():
            entry = program_entry(Path(job.path), problem)
    except Exception as e:  # a program that cannot be read: its failure says why
        entry = None
        problem = problem or f"{e.__class__.__name__}: {' '.join(str(e).split())}"
    return job.path, problem, entry


def run_programs(
    out: str | Path,
    jobs: Sequence[ProgramJob],
    *,
    workers: int | None = None,
    executor: cf.Executor | None = None,
    progress: Progress | None = None,
) -> ProgramCampaignResult:
    """Fly every program to its end (one task each; a finished one is only read) and collect
    the folders and the report entries."""
    result = ProgramCampaignResult(Path(out))
    with contextlib.ExitStack() as stack:
        if executor is None and jobs:
            n = workers or os.cpu_count() or 1
            # spawn, not fork: fresh interpreters read SINGLE_THREAD_ENV before numpy loads
            stack.enter_context(child_env(SINGLE_THREAD_ENV))
            executor = stack.enter_context(
                cf.ProcessPoolExecutor(
                    max_workers=min(n, len(jobs)), mp_context=mp.get_context("spawn")
                )
            )
        futures = {executor.submit(fly_program_job, j): j for j in jobs} if jobs else {}
        for done, fut in enumerate(cf.as_completed(futures), start=1):
            job = futures[fut]
            entry = None
            try:
                path, problem, entry = fut.result()
            except Exception as e:  # a dead worker fails this program only
                why = " ".join(str(e).split()) or e.__class__.__name__
                path, problem = job.path, (
                    f"worker lost ({e.__class__.__name__}: {why}); run the same command again "
                    "to continue it where it stopped"
                )  # fmt: skip
            if problem is None:
                result.program_dirs.append(Path(path))
            else:
                result.failures.append((Path(path).name, problem))
            if entry is not None:
                result.entries[Path(path).name] = entry
            if progress is not None:
                progress(done, len(jobs), Path(path).name)
    result.program_dirs.sort()
    return result

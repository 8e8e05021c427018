"""Closed-loop campaigns on the stand-in: many sorties per policy, in parallel worker processes.

Each sortie is 3 baseline + K planner maneuvers flown on its own JSBSim F-16 (fuel and Mach
carried from card to card, transitions flown, pilot noise seeded per run) over real loopback UDP
on its own ephemeral port, through the same fly -> update -> plan functions a person uses.
Run r of every policy uses seed SEED + r, so the policies meet the same pilot noise draws;
with several settings profiles (`--profiles paper,ftplan`) every profile flies every policy
on the same seeds, into OUT/<profile>-<policy>-<run>/. With several fuel budgets
(`--fuel-budgets none,1500`: the count-limited sortie and a 1500-lb one) every budget flies every
profile and policy on the same seeds too, into OUT/<profile>-<budget>-<policy>-<run>/ (budget
`count` or e.g. `1500lb`). With several truths (`--truths nominal,cmq-minus30`: the stand-in's
pitch aerodynamics, configs/truths/) every truth flies every cell on the same seeds too, into
OUT/<profile>-[<budget>-]<truth>-<policy>-<run>/; each sortie's folder names its truth.

Any concurrent.futures.Executor runs the sorties: ProcessPoolExecutor by default, or e.g. a
Dask cluster's `distributed.Client(...).get_executor()` passed as `executor=`.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import json
import math
import multiprocessing as mp
import os
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ftplan import cycle
from ftplan.core.durability import sync_deferred
from ftplan.core.errors import ConfigError, FtplanError, SortieError
from ftplan.core.fileio import atomic_write_text, move_aside, read_mapping
from ftplan.core.threads import one_blas_thread
from ftplan.settings import DEFAULT_PROFILE, Settings, load_settings, with_fuel_budget
from ftplan.sortie.folder import POLICIES, Phase, Sortie
from ftplan.sources import StandInSource, make_standin

if TYPE_CHECKING:
    from ftplan.sim.simconfig import SimConfig
    from ftplan.sim.truths import Truth

CampaignProgress = Callable[[int, int, str], None]

# One BLAS thread per worker: the workers already fill the cores, and a multithreaded BLAS on
# the GP's small matrices under that load made one hyperparameter fit ~30x slower (measured).
SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@contextlib.contextmanager
def child_env(env: dict[str, str]) -> Iterator[None]:
    """Environment that spawned worker processes inherit (restored afterwards)."""
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def parse_policies(text: str) -> list[str]:
    pols = [p.strip() for p in text.split(",") if p.strip()]
    bad = [p for p in pols if p not in POLICIES]
    if not pols or bad:
        raise SortieError(
            f"--policies: {', '.join(bad) or 'none given'}: choose from {', '.join(POLICIES)}"
        )
    return list(dict.fromkeys(pols))


@dataclass(frozen=True)
class SortieJob:
    """One sortie of a campaign. settings and sim are the campaign's snapshot, loaded once in
    the parent (jobs_for) and pickled to the worker: configs/ is not read again while the
    campaign runs, so every sortie of a (profile, budget) flies the same config."""

    path: str
    policy: str
    seed: int
    settings: Settings
    sim: SimConfig | None = None  # the stand-in's configs/sim.yaml; None: read it in the worker
    profile: str = DEFAULT_PROFILE
    fuel_budget_lb: float | None = None
    count_limited: bool = False  # --fuel-budgets none: no budget, whatever the config says
    truth: Truth | None = None  # the stand-in's aerodynamics (None: nominal)


def parse_fuel_budgets(text: str) -> list[float | None]:
    """--fuel-budgets: comma-separated lb, or `none` for the count-limited sortie."""
    out: list[float | None] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if part.lower() in ("none", "count"):
            out.append(None)
            continue
        try:
            lb = float(part)
        except ValueError:
            lb = math.nan
        if not (math.isfinite(lb) and lb > 0):
            raise ConfigError(f"--fuel-budgets: {part!r}: need 'none' or a positive number of lb")
        out.append(lb)
    if not out:
        raise ConfigError("--fuel-budgets: none given (e.g. none,1500)")
    return list(dict.fromkeys(out))


def budget_tag(budget_lb: float | None) -> str:
    """The folder-name part of a fuel budget: `count` (count-limited) or e.g. `1500lb`."""
    return "count" if budget_lb is None else f"{budget_lb:g}lb"


def _job_settings(
    config: str | Path | None,
    profile: str,
    planner_maneuvers: int | None,
    fuel_budget_lb: float | None,
    fuel_reserve_lb: float | None,
    count_limited: bool,
) -> Settings:
    """The settings of one (profile, budget) of a campaign: a bad config or budget fails here."""
    settings = load_settings(config, profile=profile)
    if planner_maneuvers is not None:
        settings = dataclasses.replace(settings, planner_maneuvers=planner_maneuvers)
    if count_limited:
        fb = dataclasses.replace(settings.fuel_budget, budget_lb=None)
        settings = dataclasses.replace(settings, fuel_budget=fb)
    return with_fuel_budget(settings, fuel_budget_lb, fuel_reserve_lb)


def fly_sortie(job: SortieJob) -> str:
    """Fly one whole sortie on the stand-in; returns its folder. A finished sortie is kept; one
    flown only in part (a killed run, a dead worker) is moved to OUT/discarded/ and flown again
    from the start, so that its numbers depend on its seed alone."""

    path = Path(job.path)
    sortie = Sortie.load(path) if (path / "sortie.yaml").exists() else None
    if sortie is not None and sortie.phase is not Phase.DONE:
        move_aside(path)
        sortie = None
    if sortie is not None:
        _check_truth(sortie, job)
    if sortie is None:
        sortie = Sortie.create(
            path, job.policy, job.settings, seed=job.seed, source="sim", truth=job.truth
        )
    fly_phases(sortie, job.seed, job.sim)
    return str(path)


def fly_phases(sortie: Sortie, seed: int | None, sim: SimConfig | None = None) -> None:
    """Fly a sortie on the stand-in from the phase it is in to done, headless (a program's
    sortie resumes here where it stopped). seed: the stand-in's pilot noise for the aircraft
    made at the first card flown (None: make_standin's own, from the sortie's seed and the
    cards recorded)."""
    standin = None
    while (ph := sortie.phase) is not Phase.DONE:
        if ph is Phase.FLY:
            if standin is None:  # one aircraft for the whole sortie: fuel and Mach carry over
                standin = make_standin(sortie, seed=seed, sim_cfg=sim)
            with StandInSource(standin) as source:
                source.record_card(sortie)
        elif ph is Phase.UPDATE:
            slot = sortie.slots()[-1]
            rec = read_mapping(slot.recording_path) if slot.recording_path.exists() else {}
            if rec.get("reason") != "complete":  # cut short by a killed run: fly it again
                cycle.discard_recording(sortie, slot)
                standin = None
                continue
            # the stand-in flies the card it is given (the paper's procedure ingests every
            # maneuver, e.g. the fixed card's M0.5 / 4 g it cannot hold): accepted, and marked
            # in the debrief's accepted_partial
            cycle.update(sortie, accept_partial=True)
        elif ph is Phase.FIT_BASELINE:
            cycle.fit_baseline(sortie)
        elif ph is Phase.PLAN:
            cycle.plan(sortie)


def _check_truth(sortie: Sortie, job: SortieJob) -> None:
    """A kept sortie must have been flown on the job's truth (same name and same tables)."""
    from ftplan.sim.truths import NOMINAL, sortie_truth

    want = job.truth or NOMINAL
    if sortie_truth(sortie).aero != want.aero or sortie.truth_name != want.name:
        raise SortieError(
            f"{sortie.path}: flown on truth {sortie.truth_name!r}, not {want.name!r} as asked; "
            "move it away or use another OUT"
        )


def _run_job(job: SortieJob) -> tuple[str, str | None]:
    """Worker entry: (folder, None) or (folder, one-line error). Never raises across processes."""

    try:
        # one os.sync() per sortie instead of an fsync per file (ftplan.durability): a
        # campaign re-flies an incomplete sortie from its seed
        with one_blas_thread(), sync_deferred():  # one_blas_thread: also on a cluster worker
            return fly_sortie(job), None
    except FtplanError as e:
        return job.path, " ".join(str(e).split())
    except Exception as e:  # a bug: keep the traceback in the sortie folder, report one line
        tb = traceback.format_exc()
        try:
            Path(job.path).mkdir(parents=True, exist_ok=True)
            atomic_write_text(Path(job.path) / "error.txt", tb)
        except OSError:
            pass
        return job.path, f"{e.__class__.__name__}: {e} (traceback in {job.path}/error.txt)"


def _finished(job: SortieJob) -> bool:
    """Done, and on the job's truth (else the job runs and reports the mismatch)."""
    path = Path(job.path)
    try:
        if not (path / "sortie.yaml").exists():
            return False
        sortie = Sortie.load(path)
        _check_truth(sortie, job)
        return sortie.phase is Phase.DONE
    except FtplanError:
        return False  # broken: let the job report it


def _outcome(fut: cf.Future, job: SortieJob) -> tuple[str, str | None]:
    """The job's (folder, problem); a worker that died (BrokenProcessPool, Dask's KilledWorker,
    a lost connection) fails this sortie only, with the way to fly it again."""
    try:
        return fut.result()
    except Exception as e:
        why = " ".join(str(e).split()) or e.__class__.__name__
        return job.path, (
            f"worker lost ({e.__class__.__name__}: {why}); run the same command again to fly "
            f"it from the start with seed {job.seed}"
        )


@dataclass
class CampaignResult:
    out: Path
    sortie_dirs: list[Path] = field(default_factory=list)
    failures: list[tuple[str, str]] = field(default_factory=list)

    def write_reports(self, report: Any, wall_s: float) -> None:
        """OUT/report.json and OUT/report.txt, next to the sorties."""
        data = {**report.summary, "wall_s": wall_s, "failures": self.failures}
        atomic_write_text(self.out / "report.json", json.dumps(data, indent=1) + "\n")
        atomic_write_text(self.out / "report.txt", report.text() + f"\nwall time {wall_s:.0f} s\n")


def jobs_for(
    out: Path,
    policies: Sequence[str],
    runs: int,
    seed: int,
    config: str | Path | None,
    planner_maneuvers: int | None,
    profiles: Sequence[str] = (DEFAULT_PROFILE,),
    fuel_budget_lb: float | None = None,
    fuel_reserve_lb: float | None = None,
    fuel_budgets: Sequence[float | None] | None = None,
    truths: Sequence[Truth] | None = None,
) -> list[SortieJob]:
    """Interleave budgets, profiles and policies (run 0 of each, then run 1, ...) so partial
    results stay balanced. With `fuel_budgets` (several sortie kinds) each run's budgeted
    sorties, the long ones, come first: fewer idle workers at the end.

    The settings of each (profile, budget) and the stand-in's sim config are loaded here, once
    (a bad config or budget fails here, before anything is flown); every job carries them."""
    from ftplan.sim.simconfig import load_sim_config

    kinds: list[tuple[float | None, bool, str]] = [(fuel_budget_lb, False, "")]
    if fuel_budgets is not None:
        order: list[float | None] = [
            *sorted((b for b in fuel_budgets if b is not None), reverse=True)
        ]
        order += [None] if None in fuel_budgets else []
        kinds = [(b, b is None, f"{budget_tag(b)}-") for b in order]
    snapshot = {
        (profile, budget, count): _job_settings(
            config, profile, planner_maneuvers, budget, fuel_reserve_lb, count
        )
        for budget, count, _tag in kinds
        for profile in profiles
    }
    sim = load_sim_config()
    # with truths given every folder names its truth, nominal too; without, names as before
    members: list[tuple[Truth | None, str]] = [(None, "")]
    if truths is not None:
        members = [(t, f"{t.name}-") for t in truths]
    return [
        SortieJob(
            str(out / f"{profile}-{tag}{ttag}{policy}-{r:02d}"),
            policy,
            seed + r,
            snapshot[profile, budget, count],
            sim,
            profile,
            budget,
            count,
            truth,
        )
        for r in range(runs)
        for budget, count, tag in kinds
        for truth, ttag in members
        for profile in profiles
        for policy in policies
    ]


def run_campaign(
    out: str | Path,
    policies: Sequence[str],
    runs: int,
    *,
    workers: int | None = None,
    seed: int = 0,
    planner_maneuvers: int | None = None,
    config: str | Path | None = None,
    executor: cf.Executor | None = None,
    progress: CampaignProgress | None = None,
    profiles: Sequence[str] = (DEFAULT_PROFILE,),
    fuel_budget_lb: float | None = None,
    fuel_reserve_lb: float | None = None,
    fuel_budgets: Sequence[float | None] | None = None,
    truths: Sequence[Truth] | None = None,
) -> CampaignResult:
    """Fly runs x profiles x policies (x fuel_budgets) (x truths) sorties into
    OUT/<profile>-[<budget>-][<truth>-]<policy>-<run>/ and collect the finished folders."""
    if fuel_budgets is not None and fuel_budget_lb is not None:
        raise ConfigError("--fuel-budget and --fuel-budgets: give one of them")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = jobs_for(
        out,
        policies,
        runs,
        seed,
        config,
        planner_maneuvers,
        profiles,
        fuel_budget_lb,
        fuel_reserve_lb,
        fuel_budgets,
        truths,
    )
    result = CampaignResult(out)
    own = executor is None
    with contextlib.ExitStack() as stack:
        if own:
            n = workers or os.cpu_count() or 1
            # spawn, not fork: fresh interpreters read SINGLE_THREAD_ENV before numpy loads
            stack.enter_context(child_env(SINGLE_THREAD_ENV))
            executor = stack.enter_context(
                cf.ProcessPoolExecutor(
                    max_workers=min(n, len(jobs)), mp_context=mp.get_context("spawn")
                )
            )
        finished = [j for j in jobs if _finished(j)]  # kept, not even submitted
        futures = {executor.submit(_run_job, j): j for j in jobs if j not in finished}
        result.sortie_dirs.extend(Path(j.path) for j in finished)
        for done, fut in enumerate(cf.as_completed(futures), start=len(finished) + 1):
            path, problem = _outcome(fut, futures[fut])
            if problem is None:
                result.sortie_dirs.append(Path(path))
            else:
                result.failures.append((Path(path).name, problem))
            if progress is not None:
                progress(done, len(jobs), Path(path).name)
    result.sortie_dirs.sort()
    return result

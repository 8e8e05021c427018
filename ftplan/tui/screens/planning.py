"""Update-and-plan screen: update → (fit-baseline) → plan with a progress bar → next card.

The steps run in a daemon thread (the UI never waits on the planner) and report back with
call_from_thread; which steps run is read from the sortie's phase, so the screen also finishes
a cycle a previous session left half done (e.g. fit-baseline or plan still due).
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import StrEnum

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.css.query import NoMatches
from textual.screen import Screen
from textual.widgets import Footer, ProgressBar, Static

from ftplan.errors import FtplanError
from ftplan.presentation import fit_line, update_line
from ftplan.sortie import Card, Phase, Sortie


class StepState(StrEnum):
    PENDING = "pending"
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"
    SKIPPED = "skipped"


_MARK = {
    StepState.PENDING: "[ ]",
    StepState.RUNNING: "[>]",
    StepState.DONE: "[x]",
    StepState.FAILED: "[!]",
    StepState.SKIPPED: "[-]",
}


@dataclass(frozen=True)
class StepView:
    name: str
    state: StepState = StepState.PENDING
    detail: str = ""


STEP_NAMES = ("update", "fit-baseline", "plan", "next card")


def steps_renderable(steps: list[StepView], elapsed: dict[int, float] | None = None) -> Text:
    """One line per step; a running step shows how long it has run (fits can take minutes)."""
    text = Text()
    for i, s in enumerate(steps):
        style = {"running": "bold", "failed": "bold red", "skipped": "dim"}.get(s.state.value, "")
        text.append(f" {_MARK[s.state]} {s.name:<13}", style=style)
        text.append(f"{s.state.value:<8} ", style=style)
        text.append(s.detail)
        if s.state is StepState.RUNNING and elapsed and i in elapsed:
            text.append(f"  ({elapsed[i]:.0f} s)", style="dim")
        if i < len(steps) - 1:
            text.append("\n")
    return text


class Advance:
    """Runs the steps the sortie's phase calls for; reports through callbacks (any thread)."""

    def __init__(
        self,
        sortie: Sortie,
        on_step: Callable[[int, StepView], None],
        on_progress: Callable[[int, int], None],
    ) -> None:
        self.sortie = sortie
        self.on_step = on_step
        self.on_progress = on_progress

    def _step(self, i: int, state: StepState, detail: str = "") -> None:
        self.on_step(i, StepView(STEP_NAMES[i], state, detail))

    def run(self) -> Card | None:
        from ftplan import cycle

        s = self.sortie
        if s.phase is Phase.UPDATE:
            self._step(0, StepState.RUNNING, "ingesting the newest maneuver")
            # the director accepted after the debrief screen showed what is incomplete
            d = cycle.update(s, accept_partial=True)
            self._step(0, StepState.DONE, update_line(d))
        else:
            self._step(0, StepState.SKIPPED, "nothing new to ingest")
        if s.phase is Phase.FIT_BASELINE:
            self._step(1, StepState.RUNNING, "fitting lift/fuel/trim models and GP hyperparameters")
            f = cycle.fit_baseline(s)
            self._step(1, StepState.DONE, fit_line(f))
        else:
            self._step(1, StepState.SKIPPED, "not due" if not s.has_model else "already fitted")
        card: Card | None = None
        if s.phase is Phase.PLAN:
            self._step(2, StepState.RUNNING, f"policy {s.policy}")
            card = cycle.plan(s, progress=self.on_progress)
            chosen = "fuel budget spent, no card" if card is None else card.maneuver.id
            self._step(2, StepState.DONE, f"policy {s.policy}: {chosen}")
        else:
            self._step(2, StepState.SKIPPED, "baseline cards are fixed")
        if s.phase is Phase.DONE:
            self._step(3, StepState.DONE, "sortie complete: run `ftplan report`")
            return None
        if card is None:
            card = cycle.next_card(s)
        self._step(3, StepState.DONE, card.title())
        return card


class PlanningScreen(Screen[Card | None]):
    """Dismisses with the next card (None when the sortie is complete or a step failed)."""

    BINDINGS = [
        Binding("enter", "finish", "continue"),
        Binding("question_mark", "app.help", "help"),
    ]

    def __init__(self, sortie: Sortie, *, run: bool = True, clock=time.monotonic) -> None:
        super().__init__()
        self.sortie = sortie
        self.steps = [StepView(n) for n in STEP_NAMES]
        self.card: Card | None = None
        self.finished = False
        self.failed: str | None = None
        self._run = run
        self._clock = clock
        self._last_progress = 0.0
        self._started: dict[int, float] = {}  # clock() when each step began running
        self._lock = threading.Lock()

    def compose(self) -> ComposeResult:
        yield Static(
            f"UPDATE AND PLAN  sortie {self.sortie.name}  policy {self.sortie.policy}",
            classes="screen-title",
        )
        yield Static(steps_renderable(self.steps), id="plan-steps")
        yield Static("planner simulations / budget", id="plan-progress-label")
        yield ProgressBar(id="plan-progress", show_eta=False)
        yield Static("", id="plan-status")
        yield Footer()

    def on_mount(self) -> None:
        self._show_progress(False)  # until the planner runs (baseline cards need none)
        self.set_interval(1.0, self._redraw_steps)
        if self._run:
            # A daemon thread, not a Textual worker: quitting mid-fit must not wait minutes for
            # it (every sortie write is atomic, so an abandoned step leaves the folder intact).
            self._thread = threading.Thread(target=self._advance, name="ftplan-plan", daemon=True)
            self._thread.start()

    # ---- worker side (another thread): hand everything over with call_from_thread

    def _to_ui(self, fn: Callable[..., None], *args: object) -> None:
        def guarded() -> None:
            if self.is_mounted:  # the screen may have gone (the director quit mid-plan)
                fn(*args)

        # RuntimeError: the cockpit has closed, nobody to tell.
        with contextlib.suppress(RuntimeError, NoMatches):
            self.app.call_from_thread(guarded)

    def _advance(self) -> None:
        adv = Advance(self.sortie, self._step_from_thread, self._progress_from_thread)
        try:
            card = adv.run()
        except FtplanError as e:
            self._to_ui(self.fail, str(e))
            return
        except Exception as e:  # keep the cockpit alive; the message names what broke
            self._to_ui(self.fail, f"{type(e).__name__}: {e}")
            return
        self._to_ui(self.done, card)

    def _step_from_thread(self, i: int, view: StepView) -> None:
        self._to_ui(self.set_step, i, view)

    def _progress_from_thread(self, done: int, total: int) -> None:
        # Thousands of callbacks per plan: forward at most ~20 per second, plus the last.
        now = self._clock()
        with self._lock:
            if done < total and now - self._last_progress < 0.05:
                return
            self._last_progress = now
        self._to_ui(self.set_progress, done, total)

    # ---- UI side

    def _show_progress(self, on: bool) -> None:
        self.query_one("#plan-progress-label", Static).display = on
        self.query_one("#plan-progress", ProgressBar).display = on

    def _redraw_steps(self) -> None:
        now = self._clock()
        elapsed = {i: now - t0 for i, t0 in self._started.items()}
        self.query_one("#plan-steps", Static).update(steps_renderable(self.steps, elapsed))

    def set_step(self, i: int, view: StepView) -> None:
        if view.state is StepState.RUNNING:
            self._started.setdefault(i, self._clock())
        self.steps[i] = view
        if i == 2 and view.state is StepState.RUNNING:
            self._show_progress(True)
        self._redraw_steps()

    def set_progress(self, done: int, total: int) -> None:
        self._show_progress(True)
        bar = self.query_one("#plan-progress", ProgressBar)
        bar.update(total=max(total, 1), progress=done)
        self.query_one("#plan-progress-label", Static).update(
            f"planner simulations / budget: {done} / {total}"
        )

    def done(self, card: Card | None) -> None:
        self.card = card
        self.finished = True
        msg = "next card ready" if card is not None else "sortie complete"
        self.query_one("#plan-status", Static).update(f"{msg} — press enter to continue")
        self.app.refresh_bindings()

    def fail(self, message: str) -> None:
        self.failed = message
        self.finished = True
        for i, s in enumerate(self.steps):
            if s.state is StepState.RUNNING:
                self.steps[i] = replace(s, state=StepState.FAILED)
        self._redraw_steps()
        self.query_one("#plan-status", Static).update(
            f"FAILED: {message} — press enter to return (nothing was lost)"
        )

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action == "finish":
            return self.finished
        return True

    def action_finish(self) -> None:
        if self.finished:
            self.dismiss(self.card)

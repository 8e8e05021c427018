"""Update-and-plan screen: update → (fit-baseline) → plan with a progress bar → next card.

The steps run in a daemon thread (the UI never waits on the planner) and report back with
messages (StepChanged, PlanProgress, PlanFinished, PlanFailed); which steps run is read from
the sortie's phase, so the screen also finishes a cycle a previous session left half done
(e.g. fit-baseline or plan still due).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import replace

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.css.query import NoMatches
from textual.message import Message
from textual.reactive import reactive
from textual.screen import Screen
from textual.widgets import Footer, ProgressBar, Static

from ftplan.core.errors import FtplanError
from ftplan.presentation import fit_line, update_line
from ftplan.sortie.folder import Card, Phase, Sortie
from ftplan.tui.messages import (
    PlanFailed,
    PlanFinished,
    PlanProgress,
    StepChanged,
    StepState,
    StepView,
)

_MARK = {
    StepState.PENDING: "[ ]",
    StepState.RUNNING: "[>]",
    StepState.DONE: "[x]",
    StepState.FAILED: "[!]",
    StepState.SKIPPED: "[-]",
}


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
    """Runs the steps the sortie's phase calls for, posting StepChanged and PlanProgress
    (from whichever thread runs it; post is thread-safe)."""

    def __init__(
        self, sortie: Sortie, post: Callable[[Message], object], clock: Callable[[], float]
    ) -> None:
        self.sortie = sortie
        self.post = post
        self.clock = clock
        self._last_progress = -math.inf

    def _step(self, i: int, state: StepState, detail: str = "") -> None:
        self.post(StepChanged(i, StepView(STEP_NAMES[i], state, detail)))

    def on_progress(self, done: int, total: int) -> None:
        # Thousands of callbacks per plan: forward at most ~20 per second, plus the last.
        now = self.clock()
        if done < total and now - self._last_progress < 0.05:
            return
        self._last_progress = now
        self.post(PlanProgress(done, total))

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

    steps: reactive[tuple[StepView, ...]] = reactive(tuple(StepView(n) for n in STEP_NAMES))
    progress: reactive[tuple[int, int] | None] = reactive(None)  # (done, budget) of the plan
    finished: reactive[bool] = reactive(False, bindings=True)
    failed: reactive[str | None] = reactive(None)  # why a step failed, in one line
    status: reactive[str] = reactive("")

    def __init__(
        self, sortie: Sortie, *, run: bool = True, clock: Callable[[], float] = time.monotonic
    ) -> None:
        super().__init__()
        self.sortie = sortie
        self.card: Card | None = None
        self._run = run
        self._clock = clock
        self._started: dict[int, float] = {}  # clock() when each step began running

    def compose(self) -> ComposeResult:
        yield Static(
            f"UPDATE AND PLAN  sortie {self.sortie.name}  policy {self.sortie.policy}",
            classes="screen-title",
        )
        yield Static(steps_renderable(list(self.steps)), id="plan-steps")
        yield Static("planner simulations / budget", id="plan-progress-label")
        yield ProgressBar(id="plan-progress", show_eta=False)
        yield Static("", id="plan-status")
        yield Footer()

    def on_mount(self) -> None:
        self.set_interval(1.0, self._redraw_steps)  # a running step's seconds
        if self._run:
            # A daemon thread, not a Textual worker: quitting mid-fit must not wait minutes for
            # it (every sortie write is atomic, so an abandoned step leaves the folder intact).
            self._thread = threading.Thread(target=self._advance, name="ftplan-plan", daemon=True)
            self._thread.start()

    # ---- worker side (another thread): everything goes back as a message

    def _post(self, message: Message) -> None:
        with contextlib.suppress(RuntimeError):  # the cockpit has closed, nobody to tell
            self.post_message(message)

    def _advance(self) -> None:
        try:
            card = Advance(self.sortie, self._post, self._clock).run()
        except FtplanError as e:
            self._post(PlanFailed(str(e)))
            return
        except Exception as e:  # keep the cockpit alive; the message names what broke
            self._post(PlanFailed(f"{type(e).__name__}: {e}"))
            return
        self._post(PlanFinished(card))

    # ---- UI side

    def on_step_changed(self, msg: StepChanged) -> None:
        if msg.view.state is StepState.RUNNING:
            self._started.setdefault(msg.index, self._clock())
        steps = list(self.steps)
        steps[msg.index] = msg.view
        self.steps = tuple(steps)

    def on_plan_progress(self, msg: PlanProgress) -> None:
        self.progress = (msg.done, msg.total)

    def on_plan_finished(self, msg: PlanFinished) -> None:
        self.card = msg.card
        msg_text = "next card ready" if msg.card is not None else "sortie complete"
        self.status = f"{msg_text} — press enter to continue"
        self.finished = True

    def on_plan_failed(self, msg: PlanFailed) -> None:
        failed = StepState.FAILED
        self.steps = tuple(
            replace(s, state=failed) if s.state is StepState.RUNNING else s for s in self.steps
        )
        self.failed = msg.message
        self.status = f"FAILED: {msg.message} — press enter to return (nothing was lost)"
        self.finished = True

    def _redraw_steps(self) -> None:
        now = self._clock()
        elapsed = {i: now - t0 for i, t0 in self._started.items()}
        with contextlib.suppress(NoMatches):
            text = steps_renderable(list(self.steps), elapsed)
            self.query_one("#plan-steps", Static).update(text)

    def watch_steps(self, steps: tuple[StepView, ...]) -> None:
        self._redraw_steps()
        if steps[2].state is StepState.RUNNING:
            self._show_progress(True)

    def watch_progress(self, progress: tuple[int, int] | None) -> None:
        self._show_progress(progress is not None)  # baseline cards plan nothing: no bar
        if progress is None:
            return
        done, total = progress
        self.query_one("#plan-progress", ProgressBar).update(total=max(total, 1), progress=done)
        self.query_one("#plan-progress-label", Static).update(
            f"planner simulations / budget: {done} / {total}"
        )

    def watch_status(self, status: str) -> None:
        self.query_one("#plan-status", Static).update(status)

    def _show_progress(self, on: bool) -> None:
        self.query_one("#plan-progress-label", Static).display = on
        self.query_one("#plan-progress", ProgressBar).display = on

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action == "finish":
            return self.finished
        return True

    def action_finish(self) -> None:
        if self.finished:
            self.dismiss(self.card)

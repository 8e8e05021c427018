"""The cockpit's messages: what the listener, the stand-in and the planner tell the UI.

Each is posted from its own thread (Textual's post_message is thread-safe) and handled on the
UI thread by an `on_<name>` method of the app or the screen it was posted to.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

from textual.message import Message

if TYPE_CHECKING:
    from ftplan.sortie.folder import Card
    from ftplan.telemetry.link import LinkState

# --------------------------------------------------------------------------- the plan's steps


class StepState(StrEnum):
    PENDING = "pending"
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"
    SKIPPED = "skipped"


@dataclass(frozen=True)
class StepView:
    name: str
    state: StepState = StepState.PENDING
    detail: str = ""


# --------------------------------------------------------------------------- the link


@dataclass
class LinkSampled(Message):
    """One look at the listener thread's side, from the cockpit's one 10 Hz timer: the link's
    state (None without a listener) and the (t, Nz) points the recording tap took since."""

    link: LinkState | None
    points: list[tuple[float, float]]


# --------------------------------------------------------------------------- the stand-in


@dataclass
class StandInReady(Message):
    """The stand-in is on the card's start condition (or as near as its trim got)."""

    converged: bool
    reason: str = ""


@dataclass
class StandInFlown(Message):
    """The stand-in has flown the card; `sent` datagrams so far (the recording waits for them)."""

    problems: tuple[str, ...]
    sent: int


@dataclass
class StandInInfeasible(Message):
    """The stand-in cannot fly the card as written (e.g. out of its envelope)."""

    why: str


@dataclass
class StandInFailed(Message):
    """The stand-in stopped; one line that says what broke."""

    message: str


# --------------------------------------------------------------------------- update and plan


@dataclass
class StepChanged(Message):
    """Step `index` of the update-and-plan screen moved on (running, done, skipped, failed)."""

    index: int
    view: StepView


@dataclass
class PlanProgress(Message):
    """Planner simulations done out of the budget."""

    done: int
    total: int


@dataclass
class PlanFinished(Message):
    """Every step ran; the next card (None: the sortie is complete)."""

    card: Card | None


@dataclass
class PlanFailed(Message):
    """A step raised; one line, and nothing in the folder was lost."""

    message: str

"""Helpers shared by the cockpit's tests: sample folders, synthetic X-Plane frames over UDP,
a Pilot runner and the text of what a widget shows."""

from __future__ import annotations

import asyncio
import io
import math
import shutil
import socket
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import TypeVar

import pytest
from rich.console import Console, RenderableType
from textual.pilot import Pilot
from textual.widget import Widget

from ftplan.maneuvers.card import Maneuver
from ftplan.maneuvers.profile import commanded_g
from ftplan.settings import Settings
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.channels import CHANNEL_NAMES
from ftplan.telemetry.xplane import encode_frame
from ftplan.tui.app import CockpitApp
from ftplan.tui.widgets.card import CardPanel, card_renderable

SAMPLES = Path(__file__).parent / "samples"
T = TypeVar("T")


def plain(renderable: RenderableType, width: int = 100) -> str:
    con = Console(width=width, record=True, color_system=None, file=io.StringIO())
    con.print(renderable)
    return con.export_text()


def drive(
    app: CockpitApp, script: Callable[[Pilot], Awaitable[T]], size: tuple[int, int] = (80, 24)
) -> T:
    """Run the app headless at `size`, play `script` with its Pilot, return what it returns."""

    async def run() -> T:
        async with app.run_test(size=size) as pilot:
            return await script(pilot)

    return asyncio.run(run())


async def until(pilot: Pilot, cond: Callable[[], bool], timeout: float = 20.0) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("condition not reached in time")
        await pilot.pause(0.05)


def lines(widget: Widget) -> list[str]:
    """What the widget's region of its screen shows, line by line (children included, as
    composited on screen)."""
    strips = widget.screen._compositor.render_strips()
    r = widget.content_region
    return [strips[y].text[r.x : r.right].rstrip() for y in range(r.y, r.bottom)]


def card_text(app: CockpitApp) -> str:
    view = app.main.query_one("#card", CardPanel).view
    assert view is not None
    return plain(card_renderable(view))


def new_sortie(tmp_path: Path, settings: Settings, name: str = "sortie", seed: int = 3) -> Path:
    d = tmp_path / name
    Sortie.create(d, "fixed", settings, seed=seed)
    return d


def sample_copy(tmp_path: Path, name: str, dest: str | None = None) -> Path:
    """A copy of sample sortie `name` (tests/samples) to work on, at tmp_path/(dest or name)."""
    src = SAMPLES / name
    if not src.exists():
        pytest.skip(f"tests/samples/{name} missing: run tests/samples/make_samples.py")
    d = tmp_path / (dest or name)
    shutil.copytree(src, d)
    return d


def rewind_to_recorded(d: Path, index: int) -> None:
    """Cut a copy of the `planned` sample back to "baseline `index` recorded, not yet updated"
    (what update, fit-baseline and plan wrote after it is removed)."""
    for sub in ("model", "plans"):
        shutil.rmtree(d / sub)
        (d / sub).mkdir()
    for folder in (d / "maneuvers").iterdir():
        if int(folder.name[:2]) > index:
            shutil.rmtree(folder)
    (d / "maneuvers" / f"{index:02d}_baseline" / "debrief.yaml").unlink()


def frame(m: Maneuver, settings: Settings, t: float, fuel0: float = 4800.0) -> dict[str, float]:
    """A synthetic telemetry frame at card time t: flown exactly as commanded, 1.2 lb/s."""
    f = {name: math.nan for name in CHANNEL_NAMES}
    f.update(
        mach=m.mach,
        rho_slugft3=0.0014962,
        qbar_psf=0.7 * 1195.0 * m.mach**2,
        p_rads=0.0,
        q_rads=0.02 * math.sin(t),
        r_rads=0.0,
        alpha_rad=0.04 + 0.03 * math.sin(t),
        de_rad=-0.03,
        nz_g=float(commanded_g(m, settings.flight, t)),
        vtrue_fps=1058.0 * m.mach,
        alt_ft=15000.0,
        fuel_flow_pps=1.2,
        fuel_lb=fuel0 - 1.2 * t,
        sim_time_s=t,
    )
    return f


class Sender:
    """A UDP sender standing in for X-Plane."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = ("127.0.0.1", port)

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)

    def close(self) -> None:
        self.sock.close()


def listener_port(app: CockpitApp) -> int:
    assert app.link.listener is not None
    return app.link.listener.port


def send_card_frames(app: CockpitApp, settings: Settings, n: int, pace_s: float = 0.0) -> None:
    """n frames of the card's maneuver at 5 Hz (t = 0, 0.2, ...) to the cockpit over UDP."""
    assert app.card is not None
    s = Sender(listener_port(app))
    for i in range(n):
        s.send(encode_frame(frame(app.card.maneuver, settings, 0.2 * i)))
        if pace_s:
            time.sleep(pace_s)
    s.close()


async def record(pilot: Pilot, app: CockpitApp, settings: Settings, n: int) -> None:
    """Press r, send n frames of the card, wait until the tap has written them all."""
    await pilot.press("r")
    assert app.tap.active
    send_card_frames(app, settings, n)
    await until(pilot, lambda: app.tap.frames == n)


class StandInStub:
    """What the cockpit asks of the stand-in, without JSBSim (nothing is flown)."""

    flying = False

    def prepare(self, m: Maneuver) -> None: ...

    def fly(self, m: Maneuver) -> None: ...

    def resume(self) -> None: ...

    def stop(self, timeout: float = 5.0) -> None: ...

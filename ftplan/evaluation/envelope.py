"""Envelope map: where in Mach x alpha the data are, and how uncertain Cm still is there.

The map is the posterior sigma of Cm (the sortie's current belief, model/gp.npz) on a Mach x
alpha slice of the 8-D state at the reference altitude (ISA rho and qbar per Mach), Q = P = R = 0
and the stabilator at the fitted trim for that qbar: the same cut the evaluation grid takes,
without the Q axis. Over it go the flown states of every recorded maneuver, numbered in card
order, and a count of cards per nominal Mach, so that "we flew M0.5 seven times" shows at a
glance. A campaign gets one map per policy: sigma averaged over that policy's sorties (RMS) and
all their flown states; the counts are per sortie.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ftplan.core.atmosphere import DEG, density_slugft3, dynamic_pressure_psf
from ftplan.core.errors import SortieError
from ftplan.core.threads import one_blas_thread
from ftplan.sortie.discover import find_sorties
from ftplan.sortie.folder import Sortie
from ftplan.telemetry.recorder import RecordingError, read_telemetry

if TYPE_CHECKING:
    from ftplan.aero import AeroModels
    from ftplan.belief.gp import GPBelief
    from ftplan.settings import Settings
    from ftplan.sortie.folder import Sortie

SHADES = " .:-=+*#%@"  # text map: low -> high sigma


@dataclass(frozen=True)
class Track:
    """One recorded maneuver's flown (Mach, alpha) and its card."""

    sortie: str
    index: int  # card number in the sortie, 1-based
    kind: str  # baseline | planned
    mach_nominal: float
    mach: np.ndarray
    alpha_deg: np.ndarray


@dataclass
class EnvelopeMap:
    name: str  # sortie name, or policy name for a campaign map
    mach: np.ndarray  # (nm,)
    alpha_deg: np.ndarray  # (na,)
    sigma: np.ndarray  # (na, nm) posterior sd of Cm
    tracks: list[Track] = field(default_factory=list)
    sorties: int = 1
    kind: str = "sortie"  # sortie | policy

    def cards_by_mach(self) -> dict[float, list[Track]]:
        out: dict[float, list[Track]] = {}
        for t in sorted(self.tracks, key=lambda t: (t.mach_nominal, t.sortie, t.index)):
            out.setdefault(round(t.mach_nominal, 3), []).append(t)
        return out

    def summary(self) -> dict[str, Any]:
        """The --json part: cards per nominal Mach (per sortie for a campaign) and sigma range."""
        return {
            "name": self.name,
            "sorties": self.sorties,
            "cards_per_mach": {
                f"{m:.2f}": len(ts) / self.sorties for m, ts in self.cards_by_mach().items()
            },
            "sigma_min": float(self.sigma.min()),
            "sigma_max": float(self.sigma.max()),
        }


def slice_states(
    settings: Settings, models: AeroModels, mach: np.ndarray, alpha_deg: np.ndarray
) -> np.ndarray:
    """States (na * nm, 8) of the Mach x alpha slice, alpha-major (rows of the map)."""
    h = settings.flight.reference_altitude_ft
    rho = float(density_slugft3(h))
    qbar = np.array([float(dynamic_pressure_psf(m, h)) for m in mach])
    de = np.asarray(models.trim.de_rad(qbar), float)
    mm, aa = np.meshgrid(np.arange(mach.size), alpha_deg, indexing="xy")
    j = mm.ravel()
    n = j.size
    return np.column_stack(
        [
            mach[j],
            np.full(n, rho),
            qbar[j],
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
            aa.ravel() * DEG,
            de[j],
        ]
    )


def axes_for(
    settings: Settings, fine: bool, tracks: Sequence[Track] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Mach and alpha axes over the evaluation grid's span, widened to the flown alpha (fine: for
    figures; coarse: the text map's 0.05 Mach x 2 deg lattice, alpha descending)."""
    eg = settings.evaluation_grid
    m, a = eg.mach.values(), eg.alpha_deg.values()
    flown = [t.alpha_deg for t in tracks if t.alpha_deg.size]
    a0 = min([min(a), *(float(f.min()) for f in flown)])
    a1 = max([max(a), *(float(f.max()) for f in flown)])
    m0, m1 = min(m), max(m)
    if fine:
        # 41 x 65 nodes (0.015 Mach x ~0.45 deg), drawn with Gouraud shading: sigma is smooth
        # on these scales (its length scales span ~0.2 Mach and several degrees), and each node
        # costs a triangular solve per sortie (a campaign report solves 128 beliefs)
        return np.linspace(m0 - 0.05, m1 + 0.05, 41), np.linspace(a0 - 0.5, a1 + 0.5, 65)
    top, bottom = 2.0 * np.ceil(a1 / 2.0), 2.0 * np.floor(a0 / 2.0)
    return np.round(np.arange(m0, m1 + 1e-9, 0.05), 3), np.arange(top, bottom - 1e-9, -2.0)


def sigma_map(
    belief: GPBelief, settings: Settings, models: AeroModels, mach: np.ndarray, alpha: np.ndarray
) -> np.ndarray:
    var = belief.latent_variance(slice_states(settings, models, mach, alpha))
    return np.sqrt(var).reshape(alpha.size, mach.size)


def tracks_of(sortie: Sortie) -> list[Track]:
    """Flown Mach and alpha of every recorded maneuver, from its telemetry."""

    out = []
    for slot in sortie.iter_recorded():
        try:
            tel = read_telemetry(slot.telemetry_path)
            card = sortie.read_card(slot)
        except RecordingError as e:
            raise SortieError(str(e)) from None
        mach, alpha = np.asarray(tel["mach"], float), np.asarray(tel["alpha_rad"], float) / DEG
        ok = np.isfinite(mach) & np.isfinite(alpha)
        out.append(
            Track(sortie.name, slot.index, slot.kind, card.maneuver.mach, mach[ok], alpha[ok])
        )
    return out


def sortie_envelope(sortie: Sortie, fine: bool = False) -> EnvelopeMap:
    why: list[str] = []
    envs = envelopes_for([sortie.path], {sortie.name: sortie.policy}, fine, why)
    if not envs:
        raise SortieError(why[0] if why else f"{sortie.path}: no envelope map")
    return envs[0]


def policy_envelope(name: str, maps: Sequence[EnvelopeMap]) -> EnvelopeMap:
    """One map for many sorties: RMS sigma (same axes), all flown tracks."""
    sig = np.sqrt(np.mean([m.sigma**2 for m in maps], axis=0))
    tracks = [t for m in maps for t in m.tracks]
    return EnvelopeMap(
        name, maps[0].mach, maps[0].alpha_deg, sig, tracks, sorties=len(maps), kind="policy"
    )


def envelopes_for(
    paths: Iterable[str | Path],
    policies: dict[str, str],
    fine: bool = False,
    skipped: list[str] | None = None,
) -> list[EnvelopeMap]:
    """Per-sortie maps for one sortie, else one map per policy; `policies` maps the sortie
    names to report (those with metrics) to their policy. A sortie whose model or telemetry
    cannot be read is left out of the maps and named in `skipped`."""
    return envelope_sets(paths, policies, (fine,), skipped)[fine]


def envelope_sets(
    paths: Iterable[str | Path],
    policies: dict[str, str],
    fines: Sequence[bool],
    skipped: list[str] | None = None,
) -> dict[bool, list[EnvelopeMap]]:
    """envelopes_for at each resolution in `fines` (coarse text map, fine figure map) from one
    read of each sortie: reading a sortie's belief refactorises its K."""
    with one_blas_thread():  # one ~10^3 Cholesky per sortie: threads only thrash (measured 2x)
        return _envelopes(list(paths), policies, fines, skipped)


def _envelopes(
    paths: list[str | Path],
    policies: dict[str, str],
    fines: Sequence[bool],
    skipped: list[str] | None,
) -> dict[bool, list[EnvelopeMap]]:

    flown = []
    for p, _ in find_sorties(paths):
        try:
            s = Sortie.load(p)
            if s.name in policies:
                flown.append((s, tracks_of(s)))
        except SortieError as e:
            if skipped is not None:
                skipped.append(f"{p.name}: envelope map: {e}")
    out: dict[bool, list[EnvelopeMap]] = {fine: [] for fine in fines}
    if not flown:
        return out
    # one set of axes for all, so that a policy's maps can be averaged and policies compared
    every = [t for _, ts in flown for t in ts]
    axes = {fine: axes_for(flown[0][0].settings, fine, every) for fine in fines}

    def sigmas(s: Sortie) -> dict[bool, np.ndarray] | str:
        # one belief in memory per thread (a campaign's 128 held together took ~3 GB); two
        # threads overlap what releases the GIL: 102 -> 92 s on the 128-sortie report
        try:
            st = s.model.load()
        except SortieError as e:
            return f"{s.name}: envelope map: {e}"
        return {f: sigma_map(st.belief, s.settings, st.models, *axes[f]) for f in fines}

    with cf.ThreadPoolExecutor(max_workers=min(len(flown), os.cpu_count() or 1)) as pool:
        results = list(pool.map(sigmas, [s for s, _ in flown]))
    kept = [(s, ts, r) for (s, ts), r in zip(flown, results, strict=True) if not isinstance(r, str)]
    if skipped is not None:
        skipped.extend(r for r in results if isinstance(r, str))
    for fine in fines:
        mach, alpha = axes[fine]
        maps: dict[str, list[EnvelopeMap]] = {}
        for s, ts, r in kept:
            maps.setdefault(policies[s.name], []).append(
                EnvelopeMap(s.name, mach, alpha, r[fine], ts)
            )
        if len(kept) == 1:
            out[fine] = maps[policies[kept[0][0].name]]
        elif kept:
            out[fine] = [policy_envelope(pol, ms) for pol, ms in maps.items()]
    return out


# --------------------------------------------------------------------------- rendering


def _card_list(ts: list[Track], per_sortie: bool) -> str:
    if per_sortie:
        return ""
    return " (" + " ".join(f"{t.index}{'B' if t.kind == 'baseline' else ''}" for t in ts) + ")"


def envelope_text(env: EnvelopeMap) -> str:
    """Compact terminal map: sigma shades on a 0.05 Mach x 2 deg alpha lattice, 'o' where a
    recorded state falls in the cell, then the cards per nominal Mach."""
    m, a, s = env.mach, env.alpha_deg, env.sigma
    lo, hi = float(s.min()), float(s.max())
    level = np.zeros_like(s, dtype=int) if hi <= lo else ((s - lo) / (hi - lo) * 9).round()
    dm = np.diff(m).mean() if m.size > 1 else 0.05
    da = abs(np.diff(a).mean()) if a.size > 1 else 2.0
    flown = np.zeros(s.shape, dtype=bool)
    for t in env.tracks:
        j = np.round((t.mach - m[0]) / dm).astype(int)
        i = np.round((a[0] - t.alpha_deg) / da).astype(int)
        ok = (j >= 0) & (j < m.size) & (i >= 0) & (i < a.size)
        flown[i[ok], j[ok]] = True
    per = " per sortie" if env.sorties > 1 else ""
    title = f"{env.name}: posterior σ of Cm over Mach × α (Q = 0, δe = trim)"
    if env.sorties > 1:
        title += f", RMS over {env.sorties} sorties"
    lines = [title, f"  shade ' ' {lo:.4f} to '@' {hi:.4f};  o = flown"]
    for i, alpha in enumerate(a):
        row = "".join(
            (SHADES[int(level[i, j])] + ("o" if flown[i, j] else SHADES[int(level[i, j])]))
            for j in range(m.size)
        )
        lines.append(f"  {alpha:+5.0f}° |{row}|")
    lines.append(_mach_axis(m))
    by = env.cards_by_mach()
    counts = Counter({mm: len(ts) / env.sorties for mm, ts in by.items()})
    parts = [
        f"M{mm:.2f} ×{_count(n)}{_card_list(by[mm], env.sorties > 1)}"
        for mm, n in sorted(counts.items())
    ]
    lines.append(f"  cards by Mach{per}: " + ", ".join(parts))
    return "\n".join(lines)


def _count(n: float) -> str:
    """Cards at one Mach, per sortie in a campaign: 8, or a mean such as 4.7 (not 4.66667)."""
    return f"{n:.0f}" if float(n).is_integer() else f"{n:.1f}"


def _mach_axis(m: np.ndarray) -> str:
    """Mach labels under every other 2-character column."""
    cells = [f"{v:.2f}".lstrip("0") for v in m]
    return " " * 10 + "".join(f"{c:<4}" for c in cells[::2]) + "  Mach"


def write_envelope_figures(envs: Sequence[EnvelopeMap], out: str | Path) -> list[Path]:
    """envelope_<name>.png/.svg per map: sigma colour map, flown states, card numbers, and a
    bar of cards per nominal Mach above it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for env in envs:
        fig, (top, ax) = plt.subplots(
            2,
            1,
            figsize=(7.2, 6.4),
            sharex=True,
            gridspec_kw={"height_ratios": [1, 4]},
            constrained_layout=True,
        )
        # rasterized: in the SVG the 2,665-node mesh and the campaign maps' ~50,000 flown dots
        # are one embedded image each, not an element per cell and per dot (the SVGs took
        # 23 of the 128-sortie report's ~100 s); axes, labels and numbers stay vector
        mesh = ax.pcolormesh(
            env.mach, env.alpha_deg, env.sigma, shading="gouraud", cmap="viridis", rasterized=True
        )
        fig.colorbar(mesh, ax=ax, label="posterior σ of Cm")
        by = env.cards_by_mach()
        cmap = plt.get_cmap("autumn")
        n_cards = max((t.index for t in env.tracks), default=1)
        for t in sorted(env.tracks, key=lambda t: t.kind == "baseline"):  # baseline on top
            colour = "white" if t.kind == "baseline" else cmap((t.index - 1) / max(n_cards - 1, 1))
            ax.plot(t.mach, t.alpha_deg, ".", ms=1.5, color=colour, alpha=0.6, rasterized=True)
        if env.sorties == 1:  # card numbers, in flying order, above each Mach's tracks
            for ts in by.values():
                low = min(ts, key=lambda t: t.alpha_deg.min() if t.alpha_deg.size else np.inf)
                if low.alpha_deg.size:  # below the lowest track: the top is often off the map
                    i = int(np.argmin(low.alpha_deg))
                    ax.annotate(
                        _card_list(ts, False).strip(" ()"),
                        (low.mach[i], low.alpha_deg[i]),
                        xytext=(-4, -10),
                        textcoords="offset points",
                        ha="left",
                        fontsize=7,
                        color="white",
                        weight="bold",
                    )
        ax.set_xlabel("Mach")
        ax.set_ylabel("α (deg)")
        ax.set_ylim(env.alpha_deg.min(), env.alpha_deg.max())
        ax.set_title(
            "σ at Q = 0, δe = trim; dots: flown states (white = baseline, planned: yellow = late)",
            fontsize=9,
        )
        machs = sorted(by)
        base = [sum(t.kind == "baseline" for t in by[m]) / env.sorties for m in machs]
        plan = [sum(t.kind != "baseline" for t in by[m]) / env.sorties for m in machs]
        top.bar(machs, base, width=0.04, color="grey", label="baseline")
        top.bar(machs, plan, width=0.04, bottom=base, color="tab:orange", label="planned")
        for m, b, p in zip(machs, base, plan, strict=True):
            n = len(by[m])
            order = "" if env.sorties > 1 else f" card{'s' * (n > 1)}" + _card_list(by[m], False)
            top.text(m, b + p, f"×{_count(b + p)}{order}", ha="left", va="bottom", fontsize=7)
        top.set_ylabel("cards" + (" / sortie" if env.sorties > 1 else ""))
        top.set_ylim(0, max([b + p for b, p in zip(base, plan, strict=True)] or [1]) * 1.35)
        label = "sortie"
        if env.kind == "policy":
            label = f"policy, {env.sorties} sortie{'s' * (env.sorties > 1)}"
        top.set_title(
            f"Envelope map: {env.name} ({label})\ncards per Mach: grey baseline, orange planned",
            fontsize=10,
        )
        for suffix in ("png", "svg"):
            p = out / f"envelope_{env.name.replace('/', '-').replace(' ', '_')}.{suffix}"
            fig.savefig(p, dpi=120)
            paths.append(p)
        plt.close(fig)
    return paths

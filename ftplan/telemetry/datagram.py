"""One datagram to the channels it carries, or the reason it is dropped (PacketError).

DATA goes through the `--xplane` MapSelector when there is one (the version's map, its fit
rules, auto's version query and layout fallback); RREF values are carried forward per index
(X-Plane sends each dataref on its own schedule) and accepted only when we subscribed, except
the reply to our own version query, which only counts from the host that was asked.
"""

from __future__ import annotations

from dataclasses import dataclass

from ftplan.telemetry.channels import Frame
from ftplan.telemetry.xplane import (
    DATA_HEADER,
    RREF_HEADER,
    PacketError,
    XPlaneConfig,
    decode_data,
    decode_rref,
    default_config,
    frame_from_records,
    frame_from_rref,
)
from ftplan.telemetry.xpversion import VERSION_INDEX, MapSelector


@dataclass(frozen=True)
class Decoded:
    """The channels a datagram carries, the DATA rows the map does not know, and (RREF) the
    carried-forward values to keep once the frame is kept."""

    channels: Frame
    ignored: tuple[int, ...] = ()
    rref_values: dict[int, float] | None = None


class DatagramDecoder:
    """Decodes on the listener thread; ``reset()`` when the listener starts again."""

    def __init__(
        self,
        cfg: XPlaneConfig | None = None,
        selector: MapSelector | None = None,
        rref_to: tuple[str, int] | None = None,
    ) -> None:
        self._cfg = cfg or default_config()
        self.selector = selector
        self.rref_to = rref_to
        self.data_sender: tuple[str, int] | None = None  # where DATA comes from (version query)
        self._rref_values: dict[int, float] = {}  # latest value of every subscribed index

    @property
    def cfg(self) -> XPlaneConfig:
        """The map in use (with a selector still awaiting the version: the X-Plane 11 one)."""
        if self.selector is not None:
            return self.selector.cfg or self.selector.maps[11]
        return self._cfg

    @property
    def max_datagram_bytes(self) -> int:
        sel = self.selector
        return self._cfg.max_datagram_bytes if sel is None else sel.max_datagram_bytes

    def reset(self) -> None:
        self._rref_values = {}

    def keep(self, decoded: Decoded) -> None:
        """The frame was kept: its RREF values are the ones to carry forward."""
        if decoded.rref_values is not None:
            self._rref_values = decoded.rref_values

    def decode(self, data: bytes, addr: tuple[str, int], now: float) -> Decoded | None:
        """The datagram's channels, None when it held only our version query's reply, or
        PacketError(reason)."""
        if data[:4] == RREF_HEADER:
            return self._rref(data, addr)
        if data[:4] == DATA_HEADER or len(data) < 4:
            return self._data(data, addr, now)
        raise PacketError("bad_header")

    def _rref(self, data: bytes, addr: tuple[str, int]) -> Decoded | None:
        sel = self.selector
        values = decode_rref(data, self.cfg.max_datagram_bytes)
        if VERSION_INDEX in values and sel is not None:
            version = values.pop(VERSION_INDEX)
            asked = self.rref_to or self.data_sender
            if asked is not None and addr[0] == asked[0]:  # only from whom we asked
                sel.on_version(version)
        if not values:
            return None  # only the version reply: not telemetry
        if self.rref_to is None:
            raise PacketError("rref_unsubscribed")
        if sel is not None and sel.refused is not None:
            raise PacketError("map_mismatch", sel.refused)
        if sel is not None and sel.cfg is None:
            raise PacketError("awaiting_version")
        # carry the latest values forward (per index, so averaged datarefs stay averaged),
        # kept once the frame is
        values = {**self._rref_values, **values}
        channels, ignored = frame_from_rref(values, self.cfg)
        return Decoded(channels, ignored, values)

    def _data(self, data: bytes, addr: tuple[str, int], now: float) -> Decoded:
        sel = self.selector
        records = decode_data(data, self.cfg.max_datagram_bytes)
        if sel is None:
            return Decoded(*frame_from_records(records, self.cfg))
        if sel.awaiting_version:
            sel.settle_from_rows(records)
            if sel.cfg is None:
                sel.observe(records)  # the layout fallback if the version query goes unanswered
                self.data_sender = (addr[0], sel.command_port)
                raise PacketError("awaiting_version")
        return Decoded(*sel.check(records, now))

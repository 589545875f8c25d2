"""The MAVLink mission protocol, client side (upload, download, clear), and a loopback vehicle.

The protocol (mavlink.io, "Mission Protocol"), as this client speaks it:

Upload
    ``MISSION_COUNT`` (re-sent every ``resend_s`` until the vehicle starts requesting); then the
    vehicle asks for each item with ``MISSION_REQUEST_INT`` (or the deprecated
    ``MISSION_REQUEST``, answered alike with ``MISSION_ITEM_INT``) and the client answers every
    request for an item it has, in whatever order and as often as it comes (a repeated request
    means the item was lost); an item not answered within ``item_resend_s`` is sent again. The
    vehicle ends with ``MISSION_ACK``: ``MAV_MISSION_ACCEPTED``, or an error, named in words
    (:data:`MISSION_RESULTS`).
Download
    ``MISSION_REQUEST_LIST`` (re-sent until ``MISSION_COUNT`` comes), then ``MISSION_REQUEST_INT``
    for each item in order (re-sent until that item comes; items out of sequence are dropped),
    then ``MISSION_ACK`` (accepted) to end the vehicle's side.
Clear
    ``MISSION_CLEAR_ALL`` (re-sent until ``MISSION_ACK``).
Bounds
    The spec leaves the retry policy to the client; this one: ``retries`` (default 10,
    :data:`RETRIES`) re-sends of one message with nothing heard from the vehicle, the count
    starting again at every answer (a request during an upload; during a download the item
    asked for, or any other item: a late duplicate), since a vehicle that answers is alive and
    a silence then is loss, not absence; and ``timeout_s`` for the whole operation, whatever
    happens (a vehicle that keeps answering, but never what was asked, included). At 20 % loss
    each way a round trip fails 36 % of the time: the spec's 5 retries (6 tries) give up one
    exchange in ~460 (0.36^6), a 21-item download (22 exchanges) in ~21; 10 retries give up
    one exchange in ~76 000 (0.36^11), a download in ~3 400 (at 5 % loss, ~1 in 6e9). The
    price is the time to give up on a vehicle that never answers: at most
    ``min(timeout_s, (retries + 1) * resend_s)`` seconds, 16.5 s with the defaults (9 s with 5
    retries), an item the vehicle stopped answering after 11 x 250 ms = 2.75 s.
Cancel
    On giving up, on ``cancel`` (a :class:`threading.Event`) and on Ctrl-C the client sends
    ``MISSION_ACK`` with ``MAV_MISSION_OPERATION_CANCELLED`` (twice: it has no answer, and a
    lossy link may eat one), so that the vehicle drops the items it has and keeps its stored
    mission. The protocol makes the vehicle replace its mission only on the last item
    (accepted); the client helps by never clearing the vehicle's mission before an upload
    (no ``MISSION_CLEAR_ALL``: an upload replaces the mission whole, or not at all), by never
    sending an item that was not asked for except as the re-send of the one last asked for, and
    by saying, when it gives up after the last item was sent but before the acknowledgement
    came, that the vehicle may hold the new mission (read it back with ``flypath download``).

Items are :class:`flypath.mission.MissionItem` (the sequence number is the list index); on the
wire latitude and longitude are ``round(deg * 1e7)`` and the parameters and altitude float32, so
what a vehicle stores is :func:`as_sent` of what was uploaded (:func:`same_mission` compares).

:class:`LoopbackVehicle` is the vehicle side, on UDP 127.0.0.1 in a thread, for the tests and
for trying the protocol without a drone; it can drop, duplicate and reorder packets (a seeded
:class:`numpy.random.Generator`) or never answer.

Needs pymavlink (the extra ``mavlink``).
"""

from __future__ import annotations

import heapq
import math
import re
import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from flypath.export import ExportError
from flypath.mission import MissionItem

__all__ = ["MavlinkError", "MissionRejected", "MissionCancelled", "UploadReport",
           "MissionComparison", "MISSION_RESULTS", "result_words", "connect", "upload_mission",
           "download_mission", "clear_mission", "upload_items", "as_sent", "same_mission",
           "compare_mission", "Faults", "LoopbackVehicle"]

MISSION_RESULTS: dict[int, tuple[str, str]] = {
    0: ("MAV_MISSION_ACCEPTED", "accepted"),
    1: ("MAV_MISSION_ERROR", "a generic error: not accepting mission commands now"),
    2: ("MAV_MISSION_UNSUPPORTED_FRAME", "a coordinate frame the vehicle does not support"),
    3: ("MAV_MISSION_UNSUPPORTED", "a command the vehicle does not support"),
    4: ("MAV_MISSION_NO_SPACE", "more items than the vehicle can store"),
    5: ("MAV_MISSION_INVALID", "a parameter with an invalid value"),
    6: ("MAV_MISSION_INVALID_PARAM1", "param1 has an invalid value"),
    7: ("MAV_MISSION_INVALID_PARAM2", "param2 has an invalid value"),
    8: ("MAV_MISSION_INVALID_PARAM3", "param3 has an invalid value"),
    9: ("MAV_MISSION_INVALID_PARAM4", "param4 has an invalid value"),
    10: ("MAV_MISSION_INVALID_PARAM5_X", "param5 (x, latitude) has an invalid value"),
    11: ("MAV_MISSION_INVALID_PARAM6_Y", "param6 (y, longitude) has an invalid value"),
    12: ("MAV_MISSION_INVALID_PARAM7", "param7 (z, altitude) has an invalid value"),
    13: ("MAV_MISSION_INVALID_SEQUENCE", "an item out of sequence"),
    14: ("MAV_MISSION_DENIED", "not accepting mission commands from this sender"),
    15: ("MAV_MISSION_OPERATION_CANCELLED", "the operation was cancelled"),
}
"""``MAV_MISSION_RESULT``: code -> (name, what it says), as ``MISSION_ACK.type`` carries it."""
ACCEPTED = 0
INVALID_SEQUENCE = 13
CANCELLED = 15
RETRIES = 10
"""Default re-sends of one message with nothing heard from the vehicle since the last answer
(the module's notes, "Bounds": why 10 and not the spec's 5)."""
MISSION_TYPE = 0  # MAV_MISSION_TYPE_MISSION: flight plans (fences and rally points not handled)
GCS_SYSTEM, GCS_COMPONENT = 255, 190  # a ground station, MAV_COMP_ID_MISSIONPLANNER
NETWORK = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
_SERIAL = re.compile(r"(/dev/\S+|COM\d+)", re.IGNORECASE)
_REQUESTS = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"]
_ITEMS = ["MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"]


class MavlinkError(ExportError):
    """A mission transfer failed: the vehicle did not answer in time, refused, or it was
    cancelled (a bad address is a plain :class:`flypath.export.ExportError`)."""


class MissionRejected(MavlinkError):
    """The vehicle ended the transfer with an error ``MISSION_ACK``; ``result`` is its code."""

    def __init__(self, message: str, result: int) -> None:
        super().__init__(message)
        self.result = result


class MissionCancelled(MavlinkError):
    """The transfer was cancelled (by the caller's ``cancel`` event or by the vehicle)."""


def result_words(code: int) -> str:
    """``MAV_MISSION_RESULT`` ``code`` in words: ``'MAV_MISSION_NO_SPACE (more items than the
    vehicle can store)'``; an unknown code is said to be one."""
    name, words = MISSION_RESULTS.get(int(code), (f"MAV_MISSION_RESULT {int(code)}",
                                                  "a code this client does not know"))
    return f"{name} ({words})"


@dataclass(frozen=True)
class UploadReport:
    """What an acknowledged upload took.

    ``items``: items acknowledged; ``seconds``: from the first ``MISSION_COUNT`` to the
    ``MISSION_ACK``; ``count_sends``: ``MISSION_COUNT`` messages sent (1 when the first was
    answered); ``item_sends``: ``MISSION_ITEM_INT`` messages sent, re-sends included;
    ``requests``: item requests received; ``repeated_requests``: requests for an item asked for
    before; ``out_of_order``: requests for an item other than the next one; ``opaque_id``: the
    plan id of a MAVLink 2 acknowledgement (0 where the vehicle gives none)."""

    address: str
    items: int
    seconds: float
    count_sends: int
    item_sends: int
    requests: int
    repeated_requests: int
    out_of_order: int
    opaque_id: int = 0


# ----------------------------------------------------------------------------- items on the wire

def _f32(v: float) -> float:
    return float(np.float32(v))


def _wire(item: MissionItem) -> tuple[int, int, int, int, float, float, float, float, float]:
    """(command, frame, x, y, param1..4, z) of ``item`` as ``MISSION_ITEM_INT`` carries them."""
    lat, lon = float(item.lat), float(item.lon)
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180):
        raise ExportError(f"mission item position ({lat}, {lon}) is not a latitude, longitude")
    if not math.isfinite(float(item.alt)) or len(item.params) != 4:
        raise ExportError(f"mission item altitude {item.alt} or params {item.params} invalid")
    if not (0 <= int(item.command) < 65536 and 0 <= int(item.frame) < 256):
        raise ExportError(f"mission item command {item.command} or frame {item.frame} invalid")
    p1, p2, p3, p4 = (float(p) for p in item.params)
    return (int(item.command), int(item.frame), int(round(lat * 1e7)), int(round(lon * 1e7)),
            p1, p2, p3, p4, float(item.alt))


def as_sent(item: MissionItem) -> MissionItem:
    """``item`` as a vehicle stores it after the wire: degrees to 1e-7, float32 parameters and
    altitude (what a download gives back)."""
    cmd, frame, x, y, p1, p2, p3, p4, z = _wire(item)
    return MissionItem(cmd, frame, (_f32(p1), _f32(p2), _f32(p3), _f32(p4)), x / 1e7, y / 1e7,
                       _f32(z), bool(item.autocontinue))


def _key(item: MissionItem) -> tuple[Any, ...]:
    s = as_sent(item)
    nan = tuple("nan" if math.isnan(p) else p for p in s.params)  # NaN: "unchanged", equal
    return (s.command, s.frame, nan, s.lat, s.lon, s.alt, s.autocontinue)


def same_mission(a: Sequence[MissionItem], b: Sequence[MissionItem]) -> bool:
    """Whether two missions are the same on the wire (item for item, :func:`as_sent`)."""
    return len(a) == len(b) and all(_key(x) == _key(y) for x, y in zip(a, b, strict=True))


def upload_items(items: Sequence[MissionItem], autopilot: str) -> list[MissionItem]:
    """The items of a mission built with item 0 as home (:func:`flypath.export.build_mission`)
    that an autopilot is sent: ArduPilot takes item 0 as home (and replaces it with its own);
    PX4 flies every item, so home is left out there (as QGroundControl does)."""
    return list(items) if autopilot == "ardupilot" else list(items[1:])


def _from_message(msg: Any) -> MissionItem:
    """A received ``MISSION_ITEM_INT`` (or deprecated float ``MISSION_ITEM``) as an item."""
    scale = 1e7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
    return MissionItem(int(msg.command), int(msg.frame),
                       (float(msg.param1), float(msg.param2), float(msg.param3),
                        float(msg.param4)), msg.x / scale, msg.y / scale, float(msg.z),
                       bool(msg.autocontinue))


def _send_item(mav: Any, ts: int, tc: int, seq: int, item: MissionItem) -> None:
    cmd, frame, x, y, p1, p2, p3, p4, z = _wire(item)
    mav.mission_item_int_send(ts, tc, seq, frame, cmd, 0, int(bool(item.autocontinue)),
                              p1, p2, p3, p4, x, y, z)


# ----------------------------------------------------------------------------- the link

def _mavutil() -> Any:
    try:
        from pymavlink import mavutil
    except ImportError:  # pragma: no cover
        raise ExportError("MAVLink needs pymavlink: pip install 'flypath[mavlink]'") from None
    return mavutil


def _check_host(address: str) -> None:
    """A network address's host resolves and its port is a port (else a one-line error)."""
    rest = address.split(":", 1)[1]
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ExportError(f"MAVLink address {address!r}: write it SCHEME:HOST:PORT, e.g. "
                          f"udpout:127.0.0.1:14550 (a port 1-65535)")
    try:
        socket.getaddrinfo(host, int(port))
    except (OSError, UnicodeError) as exc:
        raise ExportError(f"MAVLink address {address!r}: cannot resolve {host!r} ({exc})") \
            from None


def connect(address: str) -> Any:
    """pymavlink's connection to ``address`` (``udpout:HOST:PORT``, ``udpin:HOST:PORT``,
    ``tcp:HOST:PORT``, ... or a serial device such as ``/dev/ttyUSB0`` or ``COM3``), or an
    :class:`~flypath.export.ExportError` saying what is wrong with it (a serial device without
    pyserial, a port that does not exist, an address of no known kind: pymavlink would read a
    file of that name as a log, or run it)."""
    mavutil = _mavutil()
    if address.startswith(NETWORK):
        _check_host(address)
    elif not _SERIAL.fullmatch(address):
        raise ExportError(f"MAVLink address {address!r}: not a network link (udpout:HOST:PORT, "
                          f"udpin:HOST:PORT, tcp:HOST:PORT) nor a serial device (/dev/..., COMn)")
    try:
        return mavutil.mavlink_connection(address, source_system=GCS_SYSTEM,
                                          source_component=GCS_COMPONENT)
    except ImportError as exc:
        raise ExportError(
            f"MAVLink address {address!r} is a serial device, which needs pyserial "
            f"(pip install pyserial); a network link is written udpout:HOST:PORT, udpin:HOST:PORT "
            f"or tcp:HOST:PORT ({exc})") from None
    except (OSError, ValueError, OverflowError) as exc:
        raise ExportError(f"MAVLink address {address!r}: cannot connect ({exc})") from None


def _check_timing(timeout_s: float, retries: int, resend_s: float, item_resend_s: float) -> None:
    for name, v in (("timeout_s", timeout_s), ("resend_s", resend_s),
                    ("item_resend_s", item_resend_s)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ExportError(f"MAVLink {name} must be a positive number of seconds (got {v!r})")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ExportError(f"MAVLink retries must be an integer >= 0 (got {retries!r})")


class _Link:
    """One operation's connection: messages from the target only, the operation's deadline,
    the caller's cancel event, and the cancel message."""

    def __init__(self, address: str, what: str, timeout_s: float, target: tuple[int, int],
                 cancel: threading.Event | None,
                 kept: str = "the vehicle keeps the mission it had") -> None:
        self.address, self.what, self.timeout_s = address, what, timeout_s
        self._kept = kept
        self.target, self.cancel_event = target, cancel
        self.conn = connect(address)
        self.start = time.monotonic()
        self.deadline = self.start + timeout_s

    def _ours(self, msg: Any) -> bool:
        ts, tc = self.target
        if ts and msg.get_srcSystem() != ts:
            return False
        if tc and msg.get_srcComponent() != tc:
            return False
        if getattr(msg, "target_system", 0) not in (0, GCS_SYSTEM):
            return False
        if getattr(msg, "target_component", 0) not in (0, GCS_COMPONENT):
            return False
        return int(getattr(msg, "mission_type", MISSION_TYPE)) == MISSION_TYPE

    def recv(self, types: list[str], due: float) -> Any:
        """The next message of ``types`` from the target before ``due`` (or the deadline), or
        ``None``; cancels (and raises) when the caller's event is set or the deadline passes."""
        while True:
            if self.cancel_event is not None and self.cancel_event.is_set():
                self.cancel()
                raise MissionCancelled(f"MAVLink {self.what} {self.address}: cancelled; "
                                       f"{self.kept()}")
            now = time.monotonic()
            if now >= self.deadline:
                return None
            if now >= due:
                return None
            msg = self.conn.recv_match(type=types, blocking=True,
                                       timeout=min(due, self.deadline) - now)
            if msg is not None and self._ours(msg):
                return msg

    def late(self) -> bool:
        return time.monotonic() >= self.deadline

    def kept(self) -> str:
        """What the vehicle holds after this operation failed."""
        return self._kept

    def cancel(self) -> None:
        """``MISSION_ACK`` ``MAV_MISSION_OPERATION_CANCELLED``, twice (it is never answered)."""
        for _ in range(2):
            self.conn.mav.mission_ack_send(*self.target, CANCELLED)

    def close(self) -> None:
        self.conn.close()


# ----------------------------------------------------------------------------- upload

@dataclass
class _Tally:
    count_sends: int = 0
    item_sends: int = 0
    requests: int = 0
    repeated: int = 0
    out_of_order: int = 0
    asked: set[int] = field(default_factory=set)
    last: int = -1  # -1: MISSION_COUNT; else the furthest item asked for (re-sent on silence)


def upload_mission(items: Sequence[MissionItem], address: str, *, timeout_s: float = 30.0,
                   retries: int = RETRIES, resend_s: float = 1.5, item_resend_s: float = 0.25,
                   target_system: int = 1, target_component: int = 1,
                   cancel: threading.Event | None = None) -> UploadReport:
    """Upload ``items`` (the sequence number is the list index) to the vehicle at ``address``.

    Returns an :class:`UploadReport` once the vehicle acknowledges ``MAV_MISSION_ACCEPTED``.
    Raises :class:`MissionRejected` on an error acknowledgement (named in words),
    :class:`MissionCancelled` on ``cancel`` or a cancel from the vehicle, :class:`MavlinkError`
    when the vehicle stops answering (after ``retries`` re-sends of one message with no request
    heard since the last, ``resend_s`` apart for ``MISSION_COUNT`` and ``item_resend_s`` for an
    item: the spec's timers, more retries than its 5, see the module's notes) or the whole
    upload takes over ``timeout_s``; then it cancels the upload on the vehicle first (see
    the module's notes). Ctrl-C cancels alike and is raised again. A bad address or item is an
    :class:`~flypath.export.ExportError` before anything is sent.
    """
    _check_timing(timeout_s, retries, resend_s, item_resend_s)
    items = list(items)
    if len(items) > 65535:
        raise ExportError(f"a MAVLink mission holds at most 65535 items (got {len(items)})")
    for it in items:
        _wire(it)
    link = _Link(address, "upload to", timeout_s, (target_system, target_component), cancel)
    try:
        return _upload(link, items, retries, resend_s, item_resend_s)
    except KeyboardInterrupt:
        link.cancel()
        raise
    finally:
        link.close()


def _upload(link: _Link, items: list[MissionItem], retries: int, resend_s: float,
            item_resend_s: float) -> UploadReport:
    n, (ts, tc), t = len(items), link.target, _Tally()

    def send(seq: int) -> float:
        if seq < 0:
            link.conn.mav.mission_count_send(ts, tc, n)
            t.count_sends += 1
            return time.monotonic() + resend_s
        _send_item(link.conn.mav, ts, tc, seq, items[seq])
        t.item_sends += 1
        return time.monotonic() + item_resend_s

    due, misses = send(-1), 0
    while True:
        msg = link.recv(_REQUESTS, due)
        if msg is None:
            if link.late() or misses >= retries:
                link.cancel()
                raise MavlinkError(_upload_gave_up(link, t, n, misses))
            misses += 1
            due = send(t.last)
            continue
        if msg.get_type() == "MISSION_ACK":
            code = int(msg.type)
            if code == ACCEPTED and n and n - 1 not in t.asked:
                continue  # not an answer to this upload: the last item was never asked for
            if code == ACCEPTED:
                return UploadReport(link.address, n, time.monotonic() - link.start,
                                    t.count_sends, t.item_sends, t.requests, t.repeated,
                                    t.out_of_order, int(getattr(msg, "opaque_id", 0)))
            raise _refused(link, code, t.last, n)
        misses, seq = 0, int(msg.seq)
        if not 0 <= seq < n:
            link.cancel()
            raise MavlinkError(f"MAVLink upload to {link.address}: the vehicle asked for item "
                               f"{seq} of a mission of {n}; upload cancelled, {link.kept()}")
        t.requests += 1
        t.repeated += seq in t.asked
        t.out_of_order += seq != max(t.asked, default=-1) + 1 and seq not in t.asked
        t.asked.add(seq)
        t.last = max(t.last, seq)  # a late duplicate of an old request does not move it back
        due = send(seq)
        if t.last != seq:
            due = time.monotonic() + item_resend_s  # on silence, re-send the furthest asked


def _upload_gave_up(link: _Link, t: _Tally, n: int, misses: int) -> str:
    took = f"{time.monotonic() - link.start:.1f} s"
    head = f"MAVLink upload to {link.address}"
    if link.late():
        head += f": not complete within the {link.timeout_s:g} s timeout"
    if t.last < 0:
        return (f"{head}: no answer to MISSION_COUNT from system {link.target[0]} after "
                f"{t.count_sends} tries in {took} (a vehicle at that address, with that system "
                f"id?); nothing was sent, {link.kept()}")
    if t.last == n - 1:
        return (f"{head}: every item sent, but no MISSION_ACK after {misses + 1} tries of the "
                f"last in {took}: the vehicle may hold the new mission or the old one (read it "
                f"back with 'flypath download')")
    return (f"{head}: no answer after item {t.last} of {n} ({misses + 1} tries, {took}); upload "
            f"cancelled, {link.kept()}")


def _refused(link: _Link, code: int, last: int, n: int) -> MavlinkError:
    where = "MISSION_COUNT" if last < 0 else f"item {last} of {n}"
    if code == CANCELLED:
        return MissionCancelled(f"MAVLink {link.what} {link.address}: the vehicle cancelled the "
                                f"transfer (at {where}); {link.kept()}")
    return MissionRejected(f"MAVLink {link.what} {link.address}: the vehicle refused (at "
                           f"{where}): {result_words(code)}; {link.kept()}", code)


# ----------------------------------------------------------------------------- download, clear

def _ask(link: _Link, send: Any, types: list[str], wait: float, retries: int, what: str,
         accept: Any = None) -> Any:
    """Send, and re-send every ``wait`` s, until a message of ``types`` that ``accept``s comes
    (an error ``MISSION_ACK`` always does); cancels and raises after ``retries`` re-sends with
    nothing heard from the vehicle. A message of ``types`` that is not the answer (an item out
    of sequence: a late duplicate) is dropped and the request sent again at once (a download
    of 22 items at the benchmark's faults: median 2.9 s, against 3.9 s waiting ``wait``
    instead, for 9 % more packets); it shows the vehicle alive, so the count starts again. The
    operation's ``timeout_s`` still bounds the whole."""
    tries = sent = 0
    while tries <= retries:
        tries, sent = tries + 1, sent + 1
        send()
        due = time.monotonic() + wait
        while (msg := link.recv(types, due)) is not None:
            if msg.get_type() == "MISSION_ACK" or accept is None or accept(msg):
                return msg
            send()  # out of sequence (a late duplicate): dropped, the expected one asked again
            tries, due = 1, time.monotonic() + wait  # and, heard, the count starts again
        if link.late():
            break
    link.cancel()
    late = f" (the {link.timeout_s:g} s timeout)" if link.late() else ""
    raise MavlinkError(f"MAVLink {link.what} {link.address}: no answer to {what} after "
                       f"{tries} tries with nothing heard ({sent} in all) in "
                       f"{time.monotonic() - link.start:.1f} s{late}; cancelled")


def download_mission(address: str, *, timeout_s: float = 30.0, retries: int = RETRIES,
                     resend_s: float = 1.5, item_resend_s: float = 0.25, target_system: int = 1,
                     target_component: int = 1,
                     cancel: threading.Event | None = None) -> list[MissionItem]:
    """The mission stored on the vehicle at ``address`` (``MISSION_REQUEST_LIST``, then each
    item in order), with the timeouts, retries, cancel and errors of :func:`upload_mission`.
    A download changes nothing on the vehicle."""
    _check_timing(timeout_s, retries, resend_s, item_resend_s)
    link = _Link(address, "download from", timeout_s, (target_system, target_component), cancel,
                 kept="nothing changed on the vehicle")
    ts, tc = link.target
    try:
        head = _ask(link, lambda: link.conn.mav.mission_request_list_send(ts, tc),
                    ["MISSION_COUNT", "MISSION_ACK"], resend_s, retries, "MISSION_REQUEST_LIST")
        if head.get_type() == "MISSION_ACK":
            raise _refused(link, int(head.type), -1, 0)
        n, items = int(head.count), []
        for seq in range(n):
            msg = _ask(link, lambda s=seq: link.conn.mav.mission_request_int_send(ts, tc, s),
                       _ITEMS, item_resend_s, retries, f"the request for item {seq} of {n}",
                       accept=lambda m, s=seq: int(m.seq) == s)
            if msg.get_type() == "MISSION_ACK":
                raise _refused(link, int(msg.type), seq, n)
            items.append(_from_message(msg))
        link.conn.mav.mission_ack_send(ts, tc, ACCEPTED)
        return items
    except KeyboardInterrupt:
        link.cancel()
        raise
    finally:
        link.close()


def clear_mission(address: str, *, timeout_s: float = 10.0, retries: int = RETRIES,
                  resend_s: float = 1.5, target_system: int = 1, target_component: int = 1) -> None:
    """Delete the mission stored on the vehicle (``MISSION_CLEAR_ALL`` until ``MISSION_ACK``)."""
    _check_timing(timeout_s, retries, resend_s, resend_s)
    link = _Link(address, "clear on", timeout_s, (target_system, target_component), None)
    ts, tc = link.target
    try:
        ack = _ask(link, lambda: link.conn.mav.mission_clear_all_send(ts, tc), ["MISSION_ACK"],
                   resend_s, retries, "MISSION_CLEAR_ALL")
        if int(ack.type) != ACCEPTED:
            raise _refused(link, int(ack.type), -1, 0)
    finally:
        link.close()


# ----------------------------------------------------------------------------- comparison

_GLOBAL_FRAMES = (0, 3, 5, 6, 10, 11)  # MAV_FRAME_GLOBAL*, *_RELATIVE_ALT*, *_TERRAIN_ALT*


@dataclass(frozen=True)
class MissionComparison:
    """A mission read back against the route it was planned from.

    ``items``: items read back; ``planned``: items the route makes; ``positioned``: items read
    back with a global position; ``max_distance_m``: the largest distance of those positions
    from the route, horizontally (``nan`` when none); ``identical``: the items read back are the
    planned ones on the wire (:func:`same_mission`)."""

    items: int
    planned: int
    positioned: int
    max_distance_m: float
    identical: bool


def compare_mission(downloaded: Sequence[MissionItem], planned: Sequence[MissionItem],
                    segments: ArrayLike, frame: Any) -> MissionComparison:
    """Compare ``downloaded`` with ``planned`` and with the route's ``segments`` (local metres
    about ``frame``, a :class:`flypath.world.geo.LocalFrame`): distances are measured to the
    route's polyline within 1 mm of the curve, so they are exact to 1 mm."""
    from flypath.export import waypoints

    pos = [it for it in downloaded
           if it.frame in _GLOBAL_FRAMES and not (it.lat == 0 and it.lon == 0)]
    worst = math.nan
    if pos:
        xy = frame.to_xy(np.array([[it.lon, it.lat] for it in pos], dtype=float))
        line = waypoints(segments, 0.001)
        a, b = line[:-1], line[1:]
        d = b - a
        dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        t = np.clip(np.einsum("pij,ij->pi", xy[:, None, :] - a[None], d) / dd, 0.0, 1.0)
        near = a[None] + t[..., None] * d[None]
        worst = float(np.sqrt(((xy[:, None, :] - near) ** 2).sum(-1)).min(axis=1).max())
    return MissionComparison(len(downloaded), len(planned), len(pos), worst,
                             same_mission(downloaded, planned))


# ----------------------------------------------------------------------------- loopback vehicle

@dataclass(frozen=True)
class Faults:
    """What the loopback link does to packets, each way: ``drop`` (fraction lost),
    ``duplicate`` (fraction delivered twice, the copy up to ``max_delay_s`` later), ``reorder``
    (fraction held back up to ``max_delay_s``, so later ones overtake it); ``silent``: the
    vehicle never answers."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    max_delay_s: float = 0.02
    silent: bool = False

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"Faults.{name} is a fraction in [0, 1]")
        if not 0.0 <= self.max_delay_s <= 10.0:
            raise ValueError("Faults.max_delay_s is in [0, 10] s")

    @property
    def any(self) -> bool:
        return bool(self.drop or self.duplicate or self.reorder)


@dataclass
class _Receiving:
    count: int
    order: list[int]
    pos: int = 0
    got: dict[int, MissionItem] = field(default_factory=dict)
    peer: Any = None  # the address the upload came from: items and a cancel from it only
    misses: int = 0
    due: float = 0.0
    stalled: bool = False


class LoopbackVehicle:
    """A MAVLink mission server (the vehicle's side) on UDP 127.0.0.1, in a thread.

    It stores a mission, answers uploads (requests each item in turn, re-requests after
    ``item_timeout_s``, gives up after ``retries`` with a cancel, replaces its mission only when
    the last item came), downloads and clears, as the protocol says; ``faults`` drops,
    duplicates and reorders packets both ways (drawn from ``rng``, a
    :class:`numpy.random.Generator`, needed then) or makes it silent. For tests it can also
    refuse (``refuse=(MAV_MISSION_RESULT, seq)``: that error as the answer to item ``seq``, or
    to ``MISSION_COUNT`` when ``seq`` is -1), stop answering an upload after ``stall_after``
    items, ask for items in another order (``request_order``, repeats allowed), and ask with
    the deprecated ``MISSION_REQUEST`` (``legacy_requests``), and play a fault sequence that
    does not depend on chance: ``script(message)`` is called with each message the vehicle
    sends and returns ``None`` to leave it to ``faults``, or the delays (s) of the copies to
    deliver: ``()`` drops it, ``(0.0,)`` sends it once, ``(0.0, 0.2)`` also 200 ms later.

    Use it as a context manager; :attr:`address` is the client's address
    (``udpout:127.0.0.1:PORT``), :attr:`mission` the stored mission, :attr:`stats` counters.
    """

    def __init__(self, *, faults: Faults | None = None, rng: np.random.Generator | None = None,
                 mission: Sequence[MissionItem] = (), capacity: int = 10_000,
                 refuse: tuple[int, int] | None = None, stall_after: int | None = None,
                 request_order: Sequence[int] | None = None, legacy_requests: bool = False,
                 item_timeout_s: float = 0.25, retries: int = 20, system: int = 1,
                 component: int = 1,
                 script: Callable[[Any], Sequence[float] | None] | None = None) -> None:
        from pymavlink.dialects.v20 import common as mavlink2

        self.faults = faults or Faults()
        if self.faults.any and not isinstance(rng, np.random.Generator):
            raise ValueError("a lossy LoopbackVehicle needs rng, a numpy.random.Generator")
        self._rng = rng
        self._mission = [as_sent(it) for it in mission]
        self.capacity, self.refuse, self.stall_after = capacity, refuse, stall_after
        self.request_order = None if request_order is None else list(request_order)
        self.legacy_requests, self.item_timeout_s, self.retries = (legacy_requests,
                                                                   item_timeout_s, retries)
        self.system, self.component, self.script = system, component, script
        self._mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)
        self._mav.robust_parsing = True
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.settimeout(0.002)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._pending: list[tuple[float, int, str, bytes, Any]] = []
        self._n = 0
        self._peer: Any = None
        self._gcs = (GCS_SYSTEM, GCS_COMPONENT)
        self._rx: _Receiving | None = None
        self._tx: list[MissionItem] | None = None
        self._done = -1  # item count of the last upload accepted (its last item: re-acked)
        self.stats = dict.fromkeys(("received", "sent", "dropped", "duplicated", "delayed",
                                    "uploads", "accepted", "cancels", "downloads", "scripted"), 0)
        self._thread = threading.Thread(target=self._run, name="loopback-vehicle", daemon=True)

    @property
    def address(self) -> str:
        return f"udpout:127.0.0.1:{self._sock.getsockname()[1]}"

    @property
    def mission(self) -> list[MissionItem]:
        with self._lock:
            return list(self._mission)

    def __enter__(self) -> LoopbackVehicle:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._sock.close()

    # the link ---------------------------------------------------------------------------

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            while self._pending and self._pending[0][0] <= now:
                _, _, kind, data, addr = heapq.heappop(self._pending)
                if kind == "out":
                    self.stats["sent"] += 1
                    self._sock.sendto(data, addr)
                else:
                    with self._lock:
                        self._peer = addr  # answers go where the message came from
                        for msg in self._mav.parse_buffer(data) or []:
                            self._handle(msg)
            with self._lock:
                self._tick(now)
            try:
                data, addr = self._sock.recvfrom(65535)
            except (TimeoutError, BlockingIOError):
                continue
            except OSError:  # closed
                return
            self.stats["received"] += 1
            if not self.faults.silent:
                self._through("in", data, addr)

    def _through(self, kind: str, data: bytes, addr: Any, msg: Any = None) -> None:
        """Queue a packet through the faults: dropped, delivered once or twice, maybe late
        (``script`` first, for a message the vehicle sends)."""
        now, f = time.monotonic(), self.faults
        plan = None if msg is None or self.script is None else self.script(msg)
        if plan is not None:
            self.stats["scripted"] += 1
            for delay in plan:
                heapq.heappush(self._pending, (now + float(delay), self._n, kind, data, addr))
                self._n += 1
            return
        if not f.any or self._rng is None:
            heapq.heappush(self._pending, (now, self._n, kind, data, addr))
            self._n += 1
            return
        u = self._rng.random(5)
        if u[0] < f.drop:
            self.stats["dropped"] += 1
            return
        copies = [u[2] * f.max_delay_s if u[1] < f.reorder else 0.0]
        if u[3] < f.duplicate:
            copies.append(u[4] * f.max_delay_s)
            self.stats["duplicated"] += 1
        self.stats["delayed"] += int(copies[0] > 0)
        for delay in copies:
            heapq.heappush(self._pending, (now + delay, self._n, kind, data, addr))
            self._n += 1

    def _send(self, msg: Any) -> None:
        if self._peer is not None:
            self._through("out", msg.pack(self._mav), self._peer, msg)

    def _ack(self, code: int) -> None:
        self._send(self._mav.mission_ack_encode(*self._gcs, code, MISSION_TYPE))

    # the protocol, vehicle side ---------------------------------------------------------

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA" or getattr(msg, "target_system", self.system) not in (
                0, self.system):
            return
        self._gcs = (msg.get_srcSystem(), msg.get_srcComponent())
        if int(getattr(msg, "mission_type", MISSION_TYPE)) != MISSION_TYPE:
            if kind != "MISSION_ACK":
                self._ack(3)  # MAV_MISSION_UNSUPPORTED: flight plans only
            return
        if kind == "MISSION_COUNT":
            self._on_count(int(msg.count))
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._on_item(int(msg.seq), _from_message(msg))
        elif kind == "MISSION_REQUEST_LIST":
            self.stats["downloads"] += 1
            self._tx = list(self._mission)
            self._send(self._mav.mission_count_encode(*self._gcs, len(self._tx), MISSION_TYPE))
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._on_request(int(msg.seq))
        elif kind == "MISSION_ACK":
            if self._rx is not None and self._rx.peer == self._peer \
                    and int(msg.type) == CANCELLED:
                self.stats["cancels"] += 1
                self._rx = None  # the partial upload is dropped; the stored mission stays
            self._tx = None
        elif kind == "MISSION_CLEAR_ALL":
            self._rx, self._mission, self._done = None, [], -1
            self._ack(ACCEPTED)

    def _on_count(self, n: int) -> None:
        rx = self._rx
        if rx is not None and rx.count == n and rx.peer == self._peer:  # the same again
            self._request(rx)
            return
        if self.refuse is not None and self.refuse[1] < 0:
            self._ack(self.refuse[0])
            return
        if n > self.capacity:
            self._ack(4)  # MAV_MISSION_NO_SPACE
            return
        self.stats["uploads"] += 1
        if n == 0:  # an empty upload clears the mission
            self._rx, self._mission, self._done = None, [], 0
            self._ack(ACCEPTED)
            return
        order = list(range(n)) if self.request_order is None else list(self.request_order)
        self._rx = _Receiving(n, order, peer=self._peer)
        self._request(self._rx)

    def _request(self, rx: _Receiving) -> None:
        seq = rx.order[rx.pos]
        if self.legacy_requests:
            msg = self._mav.mission_request_encode(*self._gcs, seq, MISSION_TYPE)
        else:
            msg = self._mav.mission_request_int_encode(*self._gcs, seq, MISSION_TYPE)
        self._through("out", msg.pack(self._mav), rx.peer, msg)
        rx.due = time.monotonic() + self.item_timeout_s

    def _on_item(self, seq: int, item: MissionItem) -> None:
        rx = self._rx
        if rx is None:
            if self._done > 0 and seq == self._done - 1:
                self._ack(ACCEPTED)  # the last item again: our acceptance was lost
            return
        if rx.stalled or rx.peer != self._peer:
            return
        if seq != rx.order[rx.pos]:  # out of sequence: dropped, the expected one asked again
            self._request(rx)
            return
        if self.refuse is not None and self.refuse[1] == seq:
            self._rx = None
            self._ack(self.refuse[0])
            return
        rx.got[seq], rx.pos, rx.misses = item, rx.pos + 1, 0
        if self.stall_after is not None and len(rx.got) >= self.stall_after:
            rx.stalled = True
            return
        if rx.pos < len(rx.order):
            self._request(rx)
            return
        self._rx = None
        if sorted(rx.got) != list(range(rx.count)):
            self._ack(INVALID_SEQUENCE)
            return
        self._mission = [rx.got[i] for i in range(rx.count)]
        self._done = rx.count
        self.stats["accepted"] += 1
        self._ack(ACCEPTED)

    def _on_request(self, seq: int) -> None:
        src = self._tx if self._tx is not None else self._mission
        if not 0 <= seq < len(src):
            self._ack(INVALID_SEQUENCE)
            return
        cmd, frame, x, y, p1, p2, p3, p4, z = _wire(src[seq])
        self._send(self._mav.mission_item_int_encode(
            *self._gcs, seq, frame, cmd, 0, int(src[seq].autocontinue), p1, p2, p3, p4, x, y, z,
            MISSION_TYPE))

    def _tick(self, now: float) -> None:
        rx = self._rx
        if rx is None or rx.stalled or now < rx.due:
            return
        rx.misses += 1
        if rx.misses > self.retries:
            self._rx = None
            self._ack(CANCELLED)  # gives up: the stored mission stays
            return
        self._request(rx)



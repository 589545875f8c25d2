"""The MAVLink mission protocol (flypath.mavlink) against the loopback vehicle: lossy uploads
read back identical, a silent vehicle ends in bounded time, requests out of order and repeated,
each MISSION_ACK error named, a cancel that keeps the stored mission, the command line.

Timers are shortened (50 ms for items) so that the file runs in seconds; the benchmark
(benchmarks/mavlink_upload.py) uses the protocol's defaults."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

pytest.importorskip("pymavlink")

from flypath.export import ExportError  # noqa: E402
from flypath.mavlink import (  # noqa: E402
    MISSION_RESULTS,
    Faults,
    LoopbackVehicle,
    MavlinkError,
    MissionCancelled,
    MissionRejected,
    as_sent,
    clear_mission,
    connect,
    download_mission,
    result_words,
    same_mission,
    upload_mission,
)
from flypath.mission import MissionItem  # noqa: E402

FAST = dict(resend_s=0.2, item_resend_s=0.05, timeout_s=10.0)
LOSSY = Faults(drop=0.2, duplicate=0.1, reorder=0.1, max_delay_s=0.02)


def _items(n: int, shift: float = 0.0) -> list[MissionItem]:
    out = [MissionItem(22, 3, (0.0, 0.0, 0.0, math.nan), 47.3769, 8.5417, 30.0)]
    out += [MissionItem(16, 3, (0.0, 0.3, 0.0, math.nan), 47.3769 + 1.234567e-5 * i + shift,
                        8.5417 + 2.345678e-5 * i, 30.0 + 0.1 * i) for i in range(1, n - 1)]
    out.append(MissionItem(21, 3, (0.0, 0.0, 0.0, math.nan), 47.3779, 8.5437, 0.0))
    return out


def _vehicle(**kw) -> LoopbackVehicle:
    return LoopbackVehicle(item_timeout_s=0.05, **kw)


def test_lossy_uploads_complete_and_read_back_identical():
    items = _items(12)
    with _vehicle(faults=LOSSY, rng=np.random.default_rng(17)) as v:
        for k in range(5):
            mission = _items(12, shift=1e-5 * k)
            rep = upload_mission(mission, v.address, **FAST)
            assert rep.items == 12 and rep.requests >= 12
            assert same_mission(v.mission, mission)
            assert same_mission(download_mission(v.address, **FAST), mission)
        stats = v.stats
    assert stats["accepted"] == 5 and stats["dropped"] > 0 and stats["duplicated"] > 0
    assert stats["delayed"] > 0
    assert not same_mission(_items(12, shift=1e-5), items)  # the comparison can fail


def test_download_gives_what_the_vehicle_stores_on_the_wire():
    items = _items(6)
    with _vehicle(mission=items) as v:
        back = download_mission(v.address, **FAST)
    assert len(back) == 6 and all(isinstance(it, MissionItem) for it in back)
    assert same_mission(back, items) and same_mission(back, [as_sent(it) for it in items])
    assert back[1].lat == round(items[1].lat * 1e7) / 1e7
    assert math.isnan(back[1].params[3])


def test_a_silent_vehicle_ends_in_bounded_time_with_a_clear_message():
    with _vehicle(faults=Faults(silent=True)) as v:
        t0 = time.monotonic()
        with pytest.raises(MavlinkError, match="no answer to MISSION_COUNT .* 4 tries"):
            upload_mission(_items(5), v.address, resend_s=0.1, retries=3, timeout_s=5.0)
        assert time.monotonic() - t0 < 1.0
        t0 = time.monotonic()
        with pytest.raises(MavlinkError, match="timeout"):  # the total bound wins
            download_mission(v.address, resend_s=0.1, retries=100, timeout_s=0.5)
        assert time.monotonic() - t0 < 1.0


def _answers(seq: int):
    """A test for the vehicle's ``MISSION_ITEM_INT`` answer for item ``seq``."""
    return lambda m: m.get_type() == "MISSION_ITEM_INT" and m.seq == seq


def _drop_first(n: int, which):
    """A ``script``: drops the first ``n`` messages ``which`` picks, passes the rest."""
    left = [n]

    def script(msg):
        if not which(msg) or left[0] == 0:
            return None
        left[0] -= 1
        return ()
    return script


def test_a_read_back_outlasts_the_spec_retries_at_one_item():
    # What failed in the benchmark (3 of 100 read-backs): one item's round trip lost 6 times
    # in a row, the spec's 5 retries. The default is 10, counted per exchange.
    items = _items(8)
    with _vehicle(mission=items, script=_drop_first(6, _answers(5))) as v:
        with pytest.raises(MavlinkError, match="item 5 of 8 after 6 tries"):
            download_mission(v.address, retries=5, **FAST)
    with _vehicle(mission=items, script=_drop_first(10, _answers(5))) as v:
        assert same_mission(download_mission(v.address, **FAST), items)
        assert v.stats["scripted"] == 10  # 10 answers lost, the 11th try answered
    drops = [_drop_first(5, _answers(k)) for k in range(8)]  # 5 lost at every item: 48 in all
    with _vehicle(mission=items, script=lambda m: next(
            (p for d in drops if (p := d(m)) is not None), None)) as v:
        assert same_mission(download_mission(v.address, retries=5, **FAST), items)


def test_an_answer_heard_starts_the_count_again_and_the_timeout_still_bounds():
    # Item 3's answers are lost for 0.8 s, but late copies of item 2 keep coming every 0.2 s:
    # 4 tries (0.4 s) with nothing heard never pass, so the download goes on and completes.
    items, start = _items(6), []

    def script(msg):
        if _answers(2)(msg):
            return (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
        if _answers(3)(msg):
            start.append(time.monotonic())
            return () if time.monotonic() - start[0] < 0.8 else None
        return None
    slow = {**FAST, "item_resend_s": 0.1}
    with _vehicle(mission=items, script=script) as v:
        assert same_mission(download_mission(v.address, retries=3, **slow), items)
        assert len(start) >= 8
    with _vehicle(mission=items, script=lambda m: () if _answers(3)(m) else None) as v:
        with pytest.raises(MavlinkError, match="item 3 of 6 after 4 tries"):
            download_mission(v.address, retries=3, **slow)  # nothing heard: 0.4 s
    with _vehicle(mission=items, script=lambda m: (0.0, 0.1, 0.2, 0.3) if _answers(2)(m)
                  else () if _answers(3)(m) else None) as v:
        t0 = time.monotonic()
        with pytest.raises(MavlinkError, match="item 3 of 6 .* timeout"):
            download_mission(v.address, retries=100, **{**slow, "timeout_s": 1.0})
        assert time.monotonic() - t0 < 1.5


def test_a_late_duplicate_request_does_not_hide_a_lost_acknowledgement():
    # What failed in the benchmark (2 of 100 uploads, fixed in a5b06a7): the vehicle accepted,
    # its MISSION_ACK was lost, and a late copy of the request for item 3 came after item 5
    # was sent; on silence the client must re-send item 5 (which the vehicle acknowledges
    # again), not item 3 (which an idle vehicle ignores).
    items, late = _items(6), []

    def script(msg):
        kind = msg.get_type()
        if kind == "MISSION_REQUEST_INT" and msg.seq == 3 and not late:
            late.append(time.monotonic() + 0.2)
            return (0.2,)  # the vehicle asks again after 50 ms; this copy comes 0.2 s late
        if kind == "MISSION_ACK" and msg.type == 0 and late:
            return () if time.monotonic() < late[0] + 0.05 else None
        return None
    with _vehicle(script=script) as v:
        rep = upload_mission(items, v.address, **FAST)
        assert same_mission(v.mission, items) and rep.repeated_requests >= 1
        assert rep.item_sends >= 8


def test_requests_out_of_order_and_repeated_are_answered():
    order = [0, 2, 1, 1, 3, 0, 4, 4, 5]
    items = _items(6)
    with _vehicle(request_order=order) as v:
        rep = upload_mission(items, v.address, **FAST)
        assert same_mission(v.mission, items)
    assert rep.requests == len(order) and rep.repeated_requests == 3 and rep.out_of_order >= 1
    with _vehicle(legacy_requests=True) as v:  # the deprecated MISSION_REQUEST alike
        upload_mission(items, v.address, **FAST)
        assert same_mission(v.mission, items)


@pytest.mark.parametrize("code", [c for c in MISSION_RESULTS if c not in (0, 15)])
def test_each_mission_ack_error_is_named_and_keeps_the_mission(code):
    old = _items(4, shift=1e-3)
    name = MISSION_RESULTS[code][0]
    with _vehicle(mission=old, refuse=(code, 2)) as v:
        with pytest.raises(MissionRejected, match=f"{name} \\(") as exc:
            upload_mission(_items(6), v.address, **FAST)
        assert exc.value.result == code and "item 2 of 6" in str(exc.value)
        assert same_mission(v.mission, old)
    assert result_words(code).startswith(name)


def test_no_space_is_the_vehicles_answer_to_mission_count():
    with _vehicle(capacity=3) as v:
        with pytest.raises(MissionRejected, match="MAV_MISSION_NO_SPACE"):
            upload_mission(_items(6), v.address, **FAST)


def test_giving_up_cancels_and_the_stored_mission_stays():
    old = _items(4, shift=1e-3)
    with _vehicle(mission=old, stall_after=3) as v:
        with pytest.raises(MavlinkError, match="after item 2 of 6.*keeps the mission"):
            upload_mission(_items(6), v.address, retries=2, **{**FAST, "timeout_s": 3.0})
        time.sleep(0.05)
        assert v.stats["cancels"] == 1 and same_mission(v.mission, old)


def test_a_cancel_event_cancels_and_the_stored_mission_stays():
    old = _items(4, shift=1e-3)
    stop = threading.Event()
    with _vehicle(mission=old, stall_after=2) as v:
        threading.Timer(0.2, stop.set).start()
        with pytest.raises(MissionCancelled, match="cancelled"):
            upload_mission(_items(6), v.address, retries=50, cancel=stop, **FAST)
        time.sleep(0.05)
        assert v.stats["cancels"] == 1 and same_mission(v.mission, old)
        assert same_mission(download_mission(v.address, **FAST), old)


def test_clear_and_an_empty_upload():
    with _vehicle(mission=_items(4)) as v:
        clear_mission(v.address, resend_s=0.2)
        assert v.mission == []
        upload_mission(_items(4), v.address, **FAST)
        upload_mission([], v.address, **FAST)
        assert v.mission == [] and download_mission(v.address, **FAST) == []


@pytest.mark.parametrize("address, words", [
    ("/dev/ttyS99", "serial device"),
    ("/bin/ls", "not a network link"),
    ("udpout:127.0.0.1", "SCHEME:HOST:PORT"),
    ("udpout:127.0.0.1:99999", "SCHEME:HOST:PORT"),
])
def test_bad_addresses_are_one_line_errors(address, words):
    try:
        import serial  # noqa: F401
        if address.startswith("/dev/"):
            words = "cannot connect"
    except ImportError:
        pass
    with pytest.raises(ExportError, match=words) as exc:
        connect(address)
    assert "\n" not in str(exc.value)


def test_bad_numbers_are_refused_before_sending():
    for kw in ({"timeout_s": 0}, {"retries": -1}, {"item_resend_s": math.nan}):
        with pytest.raises(ExportError):
            upload_mission(_items(3), "udpout:127.0.0.1:9", **kw)
    with pytest.raises(ExportError, match="latitude"):
        upload_mission([MissionItem(16, 3, (0, 0, 0, 0), 91.0, 8.0, 30.0)],
                       "udpout:127.0.0.1:9")
    with pytest.raises(ValueError, match="Generator"):
        LoopbackVehicle(faults=LOSSY)


def test_the_command_line_uploads_reads_back_and_compares(tmp_path, exit_status, capsys):
    from flypath.cli import main

    route = tmp_path / "route.json"
    assert main(["plan", "low", "--out", str(route), "--no-plot"]) == 0
    capsys.readouterr()
    fast = ["--resend", "0.2", "--item-resend", "0.05", "--origin", "47.3769,8.5417"]
    with _vehicle(faults=LOSSY, rng=np.random.default_rng(5)) as v:
        assert exit_status(["upload", str(route), "--mavlink", v.address, *fast]) == 0
        out = capsys.readouterr().out
        assert "acknowledged" in out and "read back identical" in out
        assert exit_status(["download", "--mavlink", v.address, "--compare", str(route),
                            "--out", str(tmp_path / "back.waypoints"), *fast]) == 0
        out = capsys.readouterr().out
        assert "matches" in out and "identical on the wire" in out
        assert (tmp_path / "back.waypoints").read_text().startswith("QGC WPL 110")
        assert exit_status(["download", "--mavlink", v.address, "--compare", str(route),
                            *fast, "--tolerance", "0.5"]) == 1  # another mission is planned
    with _vehicle(faults=Faults(silent=True)) as v:
        assert exit_status(["upload", str(route), "--mavlink", v.address, *fast,
                            "--retries", "1"]) == 1
        assert "no answer to MISSION_COUNT" in capsys.readouterr().err


def test_upload_refuses_a_colliding_route_unless_overridden(tmp_path, exit_status, capsys):
    import json

    from flypath.cli import main

    good = tmp_path / "good.json"
    assert main(["plan", "low", "--out", str(good), "--no-plot"]) == 0
    rec = json.loads(good.read_text())
    rec["scenario"] = "no-such-scene.json"  # does not load: the recorded verification decides
    rec["verification"]["collides"] = True
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(rec))
    capsys.readouterr()
    fast = ["--resend", "0.2", "--item-resend", "0.05", "--origin", "47.3769,8.5417"]
    with _vehicle(mission=_items(4)) as v:
        assert exit_status(["upload", str(bad), "--mavlink", v.address, *fast]) == 2
        assert "collides" in capsys.readouterr().err and v.stats["uploads"] == 0
        assert exit_status(["upload", str(bad), "--mavlink", v.address, *fast,
                            "--allow-unverified"]) == 0
        cap = capsys.readouterr()
        assert "warning" in cap.err and "sent anyway" in cap.err and v.stats["accepted"] == 1

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
import rerun as rr
from synthetic_flight_bag import FlightSpec, write_flight_bag

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_tools.view.log import FlightLog
from quad_tools.view.replay import bag_namespaces, replay


def _replayed(bag: Path, rrd: Path, batch_steps: int = 100) -> rr.chunk.LazyStore:
    rec = rr.RecordingStream("quadsim-test", recording_id=uuid.uuid4())
    rec.set_log_time_enabled(False)  # as quadsim view and the live view record
    rec.set_log_tick_enabled(False)
    rec.set_sinks(rr.FileSink(str(rrd)))
    log = FlightLog(rec, bag_namespaces(bag), load_vehicle(default_vehicle()), batch_steps=batch_steps, frame_wait=True)
    assert replay(bag, log) > 0
    log.close()
    rec.disconnect()  # the file's footer: readable as a store
    return rr.chunk.RrdReader(rrd).store()


def _columns(store: rr.chunk.LazyStore) -> str:
    return str(store.schema())


def test_a_bag_replays_into_an_rrd_on_the_sim_time_timeline(tmp_path: Path) -> None:
    spec = write_flight_bag(tmp_path / "bag", FlightSpec(duration=1.0))
    store = _replayed(tmp_path / "bag", tmp_path / "view.rrd")
    schema = _columns(store)
    assert "timeline:sim_time" in schema
    assert "timeline:log_time" not in schema  # the header stamps, not when the recorder wrote
    for path in ("/plots/quad/altitude/actual", "/plots/quad/roll/setpoint", "/plots/quad/motors", "/world/quad"):
        assert path in schema
    assert "/world/quad/model/base_link/body:Boxes3D" in schema
    assert spec.steps == 501


def test_a_vehicle_under_a_namespace_has_its_own_entities(tmp_path: Path) -> None:
    write_flight_bag(tmp_path / "bag", FlightSpec(duration=0.2, namespace="quad1"))
    assert bag_namespaces(tmp_path / "bag") == ["quad1"]
    schema = _columns(_replayed(tmp_path / "bag", tmp_path / "view.rrd"))
    assert "/plots/quad1/altitude/actual" in schema
    assert "/plots/quad/" not in schema


def test_batch_steps_below_one_is_refused() -> None:
    rec = rr.RecordingStream("quadsim-test", recording_id=uuid.uuid4())
    with pytest.raises(ValueError, match="batch_steps must be at least 1"):
        FlightLog(rec, [""], load_vehicle(default_vehicle()), batch_steps=0)

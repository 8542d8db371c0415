"""The result formats as typed schemas (strongarm.files.schema, issue 39 item 5).

The fixtures in tests/data/documents were written at commit 9bcb4e6, before the schemas
(their README says how): they must still load, the schemas must declare every field they
hold, the published JSON Schema must be the schemas', and the summary printed from the
typed document must read as the printer of 9bcb4e6 printed it (summaries.txt).
"""

from __future__ import annotations

import copy
import glob
import json
import os
import sys

import pytest
from locations import TESTS

import strongarm as sa
from strongarm.errors import InputError
from strongarm.files import schema
from strongarm.files.results import check_document

HERE = str(TESTS)
DOCS = os.path.join(HERE, "data", "documents")
FIXTURES = sorted(glob.glob(os.path.join(DOCS, "*.json")))
KINDS = {  # file -> the struct its format is read as
    "trajectory_rr.json": schema.TrajectoryDocument,
    "trajectory_scene.json": schema.TrajectoryDocument,
    "trajectory_urdf_scene.json": schema.TrajectoryDocument,
    "trajectory_effort.json": schema.TrajectoryDocument,
    "trajectory_payload_range.json": schema.TrajectoryDocument,
    "trajectory_failed.json": schema.TrajectoryDocument,
    "trajectory_anytime.json": schema.TrajectoryDocument,
    "trajectory_pose.json": schema.TrajectoryDocument,
    "payload.json": schema.PayloadDocument, "payload_curve.json": schema.PayloadDocument,
    "payload_interval.json": schema.PayloadIntervalDocument,
    "time_optimal.json": schema.TimeOptimalDocument,
    "effort_bound.json": schema.EffortBoundDocument,
    "tracking.json": schema.TrackingDocument,
}


def _load(name: str) -> dict:
    with open(os.path.join(DOCS, name)) as f:
        return json.load(f)


def _json(obj):
    """As JSON holds it (tuples as lists)."""
    return json.loads(json.dumps(obj))


def test_every_format_has_a_fixture():
    assert sorted(os.path.basename(f) for f in FIXTURES) == sorted(KINDS)
    formats = {_load(n).get("format") for n in KINDS}
    assert formats == set(schema.SCHEMAS)  # every format the product writes


@pytest.mark.parametrize("name", sorted(KINDS))
def test_a_fixture_written_before_the_schemas_still_loads(name):
    path = os.path.join(DOCS, name)
    res = sa.load_result(path)
    data = _load(name)
    assert res.success is data["success"]
    samples = data.get("t", (data.get("trajectory") or {}).get("t"))
    if name != "payload_interval.json":  # its plan's samples are under "trajectory"
        assert len(res.t) == len(samples)
    doc = schema.typed(data, name)
    assert type(doc) is KINDS[name]


@pytest.mark.parametrize("name", sorted(KINDS))
def test_the_schemas_declare_every_field_the_writers_wrote(name):
    # typed, then written back: nothing dropped, nothing added, no value changed
    data = _load(name)
    assert _json(schema.to_builtins(schema.typed(data, name))) == data


def test_the_typed_document_has_the_parts_typed():
    doc = schema.typed(_load("trajectory_scene.json"))
    assert doc.verification.clearance.passed is True
    assert doc.scene.geometry.pairs and doc.starts.tried == 4
    assert doc.robustness[1].mass_error == pytest.approx(0.05)
    failed = schema.typed(_load("trajectory_failed.json"))
    assert isinstance(failed.walk, schema.Walk) and failed.why and failed.duration is None
    assert failed.energy is schema.UNSET  # absent from the file, not null
    interval = schema.typed(_load("trajectory_payload_range.json")).payload_interval
    assert interval.ends["lower"].verification.passed
    anytime = schema.typed(_load("trajectory_anytime.json"))
    assert anytime.plan_kind == "path-timed" and anytime.anytime.paths[0].certified
    geometry = schema.typed(_load("trajectory_pose.json")).verification.geometry
    assert geometry.lines["approach"].distance_bound_m < geometry.lines["approach"].tolerance_m
    curve = schema.typed(_load("payload_curve.json"))
    assert [p.max_duration_s for p in curve.curve] == [1.0, 1.5]
    assert isinstance(curve.trajectory, schema.TrajectoryDocument)


@pytest.mark.parametrize("name, edit, match", [
    ("trajectory_rr.json", lambda d: d.update(duration="long"),
     r"field 'duration' must be a finite number or null, got str"),
    ("trajectory_rr.json", lambda d: d.update(success="yes"),
     r"field 'success' must be true or false, got str"),
    ("trajectory_rr.json", lambda d: d["verification"].update(dense_points="many"),
     r"field 'verification.dense_points' must be an integer or null, got str"),
    ("trajectory_rr.json", lambda d: d["starts"].update(tried=None),
     r"field 'starts.tried' must be an integer, got null"),
    ("trajectory_rr.json", lambda d: d.update(energy=float("inf")),
     r"field 'energy' must be a finite number, got inf"),
    ("trajectory_rr.json", lambda d: d["q"][3].__setitem__(1, float("nan")),
     r"field 'q' must be a finite number, got nan"),
    ("trajectory_scene.json", lambda d: d["robustness"][0].update(samples=2.5),
     r"field 'robustness\[0\].samples' must be an integer, got float"),
    ("payload.json", lambda d: d.update(max_payload_kg=float("nan")),
     r"field 'max_payload_kg' must be a finite number, got nan"),
    ("payload_curve.json", lambda d: d["curve"][1].update(verified=1),
     r"field 'curve\[1\].verified' must be true or false, got int"),
    ("payload.json", lambda d: d["trajectory"].update(t="none"),
     r"\(trajectory\): field 't' must be a list, got str"),
    ("effort_bound.json", lambda d: d["candidates"][0].update(limit_scale=None),
     r"field 'candidates\[0\].limit_scale' must be a finite number, got null"),
    ("time_optimal.json", lambda d: d["arcs"][0][0].__setitem__(2, "sideways"),
     r"field 'arcs' holds the invalid value 'sideways'"),
    ("time_optimal.json", lambda d: d["arcs"][0][0].pop(),
     r"field 'arcs' must be a list of length 3, got \[0.0, "),
    ("effort_bound.json", lambda d: d["candidates"][1].pop("limit_scale"),
     r"field 'candidates\[1\].limit_scale' is missing"),
    ("tracking.json", lambda d: d.update(kp="stiff"),
     r"field 'kp' must be a list, got str"),
])
def test_a_damaged_document_is_refused_naming_the_field(name, edit, match):
    data = copy.deepcopy(_load(name))
    edit(data)
    with pytest.raises(InputError, match=match):
        check_document(data, name, need_samples=False)


def test_a_damaged_file_is_refused_on_load_naming_the_field(tmp_path):
    data = _load("trajectory_rr.json")
    data["wall_time_s"] = "fast"
    path = tmp_path / "r.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match=r"r\.json.*field 'wall_time_s' must be a finite"):
        sa.load_result(str(path))


def test_the_writer_declares_its_fields():
    with pytest.raises(TypeError, match="(?i)unexpected keyword argument 'speling'"):
        schema.TrajectoryDocument(speling=1)


def test_a_fresh_result_is_written_as_its_schema_says():
    robot = sa.PlanarRR()
    task = sa.Task(start_position=[-2.09, 0.0], end_position=[1.01, 0.26])
    limits = sa.Limits.percent_of_static(robot, [50, 75])
    res = sa.solve(sa.Request(robot, task, limits, n_splines=6), starts=2, seed=0, jobs=1,
                   transcription=False)
    data = res.to_dict(11)
    doc = schema.typed(json.loads(json.dumps(data)), "fresh")
    assert isinstance(doc, schema.TrajectoryDocument) and doc.success
    assert _json(schema.to_builtins(doc)) == _json(data)  # every written field declared
    assert list(data)[:3] == ["format", "units", "success"]


def test_the_published_json_schema_is_the_schemas():
    # regenerate with: python -m strongarm.files.schema docs/schema
    root = os.path.dirname(HERE)
    for name, sch in schema.json_schemas().items():
        with open(os.path.join(root, "docs", "schema", f"{name}.json")) as f:
            assert f.read() == schema.schema_text(sch), f"docs/schema/{name}.json is stale"
    assert len(glob.glob(os.path.join(root, "docs", "schema", "*.json"))) == len(
        schema.json_schemas())


def test_the_summary_reads_as_the_printer_of_9bcb4e6_printed_it():
    sys.path.insert(0, DOCS)
    try:
        from summaries import summaries
    finally:
        sys.path.remove(DOCS)
    with open(os.path.join(DOCS, "summaries.txt")) as f:
        assert summaries() == f.read()

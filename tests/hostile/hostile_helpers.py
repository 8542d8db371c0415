"""Helpers the hostile-input tests share (tests/hostile/): run the command line in-process and
check it left no file and no traceback, write spec and MoveIt files."""

from __future__ import annotations

import json
import os
from pathlib import Path

from locations import DATA as DATA_DIR

from strongarm.cli import main


def _run(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = sorted(os.listdir(tmp_path))
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    if code != 0:
        assert sorted(os.listdir(tmp_path)) == before  # nothing left behind
    return code, err


DATA = DATA_DIR / "t1_result.json"  # a verified planar RR plan (T1)


MBM = DATA_DIR / "mbm" / "box_panda"


PANDA_JOINTS = [f"panda_joint{k}" for k in range(1, 8)]


def _cli(argv, capsys, folder: Path) -> tuple[int, str, str]:
    """``main(argv)``: exit code, stdout, stderr; the folder must be left unchanged."""
    before = sorted(p.name for p in folder.iterdir())
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert sorted(p.name for p in folder.iterdir()) == before, "a file was left behind"
    assert "Traceback" not in err and "internal error" not in err, err
    return code, out, err


def _one_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("strongarm")]
    assert len(lines) == 1 and len(err.strip().splitlines()) == 1, err
    return lines[0]


def _yaml(path: Path, msg: dict) -> Path:
    import yaml

    path.write_text(yaml.safe_dump(msg))
    return path


def _panda_spec(folder: Path, request: Path | None = None, mass: float = 2.0) -> Path:
    spec = folder / "panda.toml"
    task = f'moveit = "{request}"' if request else \
        "start_position = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\n" \
        "end_position = [0.5, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]"
    spec.write_text(f'[robot]\nurdf = "example:panda"\njoints = {json.dumps(PANDA_JOINTS)}\n'
                    f'[robot.payload]\nmass = {mass}\nframe = "panda_hand_tcp"\n'
                    f"[task]\n{task}\n[solve]\nstarts = 1\n")
    return spec


def _plate(dims, orientation=(0.0, 0.0, 0.0, 1.0)) -> dict:
    return {"world": {"collision_objects": [
        {"id": "plate", "primitives": [{"type": "box", "dimensions": list(dims)}],
         "primitive_poses": [{"position": [0.6, 0.0, 0.4], "orientation": list(orientation)}]}]}}


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return p


def _refused(path: Path, capsys, match: str) -> None:
    out = path.parent / "r.json"
    code = main(["solve", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert match in err and not out.exists(), err

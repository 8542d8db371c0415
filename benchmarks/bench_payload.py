"""Heaviest payload: the mass as a decision variable (``--method nlp``) against bisection.

Each setting is answered both ways, one after the other in this one run, with the same
settings, seed and jobs, from the same warm kernel cache (one untimed run first compiles
the kernels and fills the time-optimal cache of each setting):

  T1          the paper's T1 on the RR arm, 0.409 / 0.121 N*m, 6 splines (README)
  UR5         examples/ur5_payload.toml with its own [solve] (4 splines, T <= 10 s)
  UR5-6-60    the same with 6 splines and T <= 60 s (the issue's setting)

Printed per setting: the certified mass (kg) and wall time (s) of each method and their
ratios (nlp / bisect). Usage: python benchmarks/bench_payload.py [--jobs 2]
[--settings T1,UR5,UR5-6-60]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _spec(tmp: Path, splines: int | None, max_duration: float | None) -> str:
    text = (ROOT / "examples" / "ur5_payload.toml").read_text()
    if splines is not None:
        text = re.sub(r"(?m)^splines = \d+", f"splines = {splines}", text)
    if max_duration is not None:
        text = re.sub(r"(?m)^max_duration = [0-9.]+", f"max_duration = {max_duration}", text)
    path = tmp / f"ur5_{splines}_{max_duration}.toml"
    path.write_text(text)
    return str(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--settings", default="T1,UR5,UR5-6-60")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="strongarm-bench-payload-"))
    env = dict(os.environ, STRONGARM_CACHE=str(tmp / "cache"))
    settings = {
        "T1": ["--task", "T1", "--splines", "6", "--limits", "0.409", "0.121"],
        "UR5": [_spec(tmp, None, None)],
        "UR5-6-60": [_spec(tmp, 6, 60.0)],
    }
    rows = []
    for name in args.settings.split(","):
        base = [sys.executable, "-m", "strongarm.cli", "payload", *settings[name],
                "--jobs", str(args.jobs), "--no-progress"]
        # untimed: kernels compiled, time-optimal baseline cached
        subprocess.run(base + ["--starts", "2"], env=env, capture_output=True, check=False)
        out = {}
        for method in ("nlp", "bisect"):
            path = tmp / f"{name}-{method}.json"
            t0 = time.perf_counter()
            proc = subprocess.run(base + ["--method", method, "--out", str(path)], env=env,
                                  capture_output=True, text=True, check=False)
            wall = time.perf_counter() - t0
            data = json.loads(path.read_text()) if path.exists() else {}
            mass = data.get("max_payload_kg") if data.get("success") else None
            out[method] = (mass, wall, proc.returncode)
            print(f"{name:9s} {method:6s} mass {mass} kg  wall {wall:7.1f} s  exit "
                  f"{proc.returncode}", flush=True)
        rows.append((name, out))
    print("\nsetting    nlp kg   bisect kg   nlp s   bisect s   mass ratio   time ratio")
    for name, out in rows:
        (mn, tn, _), (mb, tb, _) = out["nlp"], out["bisect"]
        mr = f"{mn / mb:.4f}" if mn and mb else "-"
        print(f"{name:9s} {mn or float('nan'):8.4f} {mb or float('nan'):10.4f} {tn:8.1f} "
              f"{tb:9.1f}   {mr:>10s}   {tn / tb:10.3f}")


if __name__ == "__main__":
    main()

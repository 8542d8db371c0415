"""Import time and validation time of the two schema libraries considered for the result
documents (issue 39 item 5): pydantic v2 and msgspec, on a ``strongarm.trajectory/1``
document of 2001 samples. Both schemas declare the same fields (the samples, the scalars,
the start counts and outcomes, the certificate's numbers).

Usage: ``python benchmarks/bench_documents.py DOC.json`` (a document written with
``strongarm solve --samples 2001 --out DOC.json``). Prints one line per measurement
(median of the repeats).
"""

import json
import statistics
import subprocess
import sys
import time

REPEATS = 30


def import_ms(statement: str) -> float:
    """Median wall time (ms) of an import ``statement`` in a fresh interpreter, less
    Python's own start."""
    def run(code: str) -> float:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        return time.perf_counter() - t
    base = statistics.median(run("pass") for _ in range(20))
    return 1e3 * (statistics.median(run(statement) for _ in range(20)) - base)


def pydantic_model():
    from pydantic import BaseModel, ConfigDict

    class Starts(BaseModel):
        tried: int
        converged: int
        succeeded: int

    class Outcome(BaseModel):
        index: int
        converged: bool
        feasible: bool
        duration: float | None = None

    class Verification(BaseModel):
        model_config = ConfigDict(extra="allow")
        passed: bool
        max_violation: float | None = None
        dense_points: int | None = None

    class Trajectory(BaseModel):
        model_config = ConfigDict(extra="allow")
        format: str
        success: bool
        status: int
        message: str
        duration: float | None = None
        energy: float | None = None
        knots: list[list[float]] | None = None
        t: list[float]
        q: list[list[float]]
        qd: list[list[float]]
        qdd: list[list[float]]
        tau: list[list[float]]
        starts: Starts
        start_outcomes: list[Outcome] = []
        verification: Verification | None = None

    return Trajectory


def msgspec_struct():
    import msgspec

    class Starts(msgspec.Struct):
        tried: int
        converged: int
        succeeded: int

    class Outcome(msgspec.Struct):
        index: int
        converged: bool
        feasible: bool
        duration: float | None = None

    class Verification(msgspec.Struct):
        passed: bool
        max_violation: float | None = None
        dense_points: int | None = None

    class Trajectory(msgspec.Struct):
        format: str
        success: bool
        status: int
        message: str
        t: list[float]
        q: list[list[float]]
        qd: list[list[float]]
        qdd: list[list[float]]
        tau: list[list[float]]
        starts: Starts
        duration: float | None = None
        energy: float | None = None
        knots: list[list[float]] | None = None
        start_outcomes: list[Outcome] = []
        verification: Verification | None = None

    return Trajectory


def timed(f) -> float:
    """Median ms of ``f()`` over :data:`REPEATS` calls."""
    out = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return 1e3 * statistics.median(out)


def main(path: str) -> None:
    import msgspec
    import pydantic

    raw = open(path, "rb").read()
    data = json.loads(raw)
    print(f"document: {len(data['t'])} samples, {len(raw) / 1e3:.0f} kB")
    print(f"python -c 'import json; json.loads(...)': {timed(lambda: json.loads(raw)):.2f} ms")
    for code in ("from pydantic import BaseModel", "import msgspec, msgspec.json"):
        print(f"{code}: {import_ms(code):.1f} ms")
    t = time.perf_counter()
    P = pydantic_model()
    P.model_validate(data)
    print(f"pydantic {pydantic.VERSION}: model built and first validation "
          f"{1e3 * (time.perf_counter() - t):.1f} ms")
    t = time.perf_counter()
    M = msgspec_struct()
    msgspec.convert(data, M)
    print(f"msgspec {msgspec.__version__}: struct built and first validation "
          f"{1e3 * (time.perf_counter() - t):.1f} ms")
    print(f"pydantic validate dict: {timed(lambda: P.model_validate(data)):.2f} ms")
    print(f"pydantic validate JSON: {timed(lambda: P.model_validate_json(raw)):.2f} ms")
    print(f"msgspec convert dict:   {timed(lambda: msgspec.convert(data, M)):.2f} ms")
    print(f"msgspec decode JSON:    {timed(lambda: msgspec.json.decode(raw, type=M)):.2f} ms")
    print(f"pydantic JSON schema:   {timed(lambda: P.model_json_schema()):.2f} ms")
    print(f"msgspec JSON schema:    {timed(lambda: msgspec.json.schema(M)):.2f} ms")


if __name__ == "__main__":
    main(sys.argv[1])

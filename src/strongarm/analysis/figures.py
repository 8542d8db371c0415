"""CSV tables and figures of the analyses, drawn from ``DIR/analysis.sqlite`` alone.

* ``first.csv`` / ``fig4.png``: per task and n, computation time, success rate, mean
  and minimum T relative to the time-optimal T (paper Fig. 4 (a)-(d)).
* ``second.csv`` / ``fig6.png``: per variant, task and n, the lowest Table 4 level at
  which a feasible trajectory was found (paper Fig. 6).

:func:`plot_all` redraws whichever of them the database has rows for.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence

from ..display.plotting import bar_panels
from ..files.atomic import write_text
from .store import BOUND_KEY, Store

FIRST_COLUMNS = (
    "task", "n_splines", "limit1_pct", "limit2_pct", "seed", "init", "solver", "n_points",
    "starts", "feasible", "converged_infeasible", "failed", "success_rate_pct",
    "cpu_time_s", "wall_clock_s", "jobs", "reference_duration_s", "reference_source",
    "mean_T_s", "min_T_s", "mean_T_ratio", "min_T_ratio", "paper_bangbang_s",
    "mean_T_over_paper", "min_T_over_paper")
SECOND_COLUMNS = (
    "analysis", "task", "n_splines", "seed", "init", "solver", "n_points", "max_failures",
    "lowest_level", "lowest_limit1_pct", "lowest_limit2_pct", "stopped_at_level",
    "complete", "starts", "feasible_T_at_lowest_s", "winner_index", "effort_seed_pct",
    "bound_pct", "cpu_time_s", "wall_clock_s")
_CONFIG = ("seed", "init", "solver", "n_points")


def write_csv(path: str, columns: Sequence[str], rows: Sequence[dict]) -> None:
    """Write ``rows`` as CSV atomically, mode 0644 (NaN/None as empty cells)."""
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=list(columns))
    w.writeheader()
    for r in rows:
        w.writerow({k: _cell(r.get(k)) for k in columns})
    write_text(path, buf.getvalue())


def _cell(v):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return v


def _mean(v: Sequence[float]) -> float:
    return sum(v) / len(v) if v else float("nan")


# ---------------------------------------------------------------- first analysis
def first_table(store: Store) -> list[dict]:
    """One dict per (task, n, limits, seed, init, solver, N) of the first analysis."""
    from .protocol import PAPER_BANGBANG_DURATIONS, PAPER_LIMITS_PCT

    groups: dict[tuple, list[dict]] = {}
    for r in store.rows("first"):
        key = (r["task"], r["n_splines"], r["limit1_pct"], r["limit2_pct"],
               *(r[c] for c in _CONFIG))
        groups.setdefault(key, []).append(r)
    refs = store.references()
    clocks = store.wall_clock("first")
    jobs = store.jobs_used("first")
    out = []
    for key in sorted(groups):
        rows = groups[key]
        task, n, l1, l2, seed, init, solver, n_points = key
        feas = [r["duration"] for r in rows if r["outcome"] == "feasible"]
        ref, source = refs.get((task, l1, l2), (None, None))
        mean_t, min_t = _mean(feas), (min(feas) if feas else float("nan"))
        paper = (PAPER_BANGBANG_DURATIONS.get(task)
                 if (l1, l2) == tuple(PAPER_LIMITS_PCT) else None)
        out.append({
            "task": task, "n_splines": n, "limit1_pct": l1, "limit2_pct": l2, "seed": seed,
            "init": init, "solver": solver, "n_points": n_points, "starts": len(rows),
            "feasible": len(feas),
            "converged_infeasible": sum(r["outcome"] == "converged-infeasible" for r in rows),
            "failed": sum(r["outcome"] == "failed" for r in rows),
            "success_rate_pct": 100.0 * len(feas) / len(rows),
            "cpu_time_s": sum(r["wall_time_s"] or 0.0 for r in rows),
            "wall_clock_s": clocks.get((task, n, seed, init, solver, n_points)),
            "jobs": ",".join(map(str, jobs)),
            "reference_duration_s": ref, "reference_source": source,
            "mean_T_s": mean_t, "min_T_s": min_t,
            "mean_T_ratio": mean_t / ref if ref else float("nan"),
            "min_T_ratio": min_t / ref if ref else float("nan"),
            "paper_bangbang_s": paper,
            "mean_T_over_paper": mean_t / paper if paper else float("nan"),
            "min_T_over_paper": min_t / paper if paper else float("nan"),
        })
    return out


def _label_value(r: dict, k: str):
    """A row's value of a label key; N is "auto" where it is the planner's default."""
    from ..nlp.options import default_points

    if k == "n_points" and r[k] == default_points(r["n_splines"]):
        return "auto"
    return r[k]


def _series(table: Sequence[dict], value: str, label_keys: Sequence[str]):
    xs = sorted({r["n_splines"] for r in table})
    configs = {tuple(_label_value(r, k) for k in label_keys[1:]) for r in table}
    series: dict[str, list[float]] = {}
    for r in table:
        extra = tuple(_label_value(r, k) for k in label_keys[1:])
        label = str(r[label_keys[0]])
        if len(configs) > 1:
            label += " (" + ", ".join(f"{k}={v}" for k, v in zip(label_keys[1:], extra,
                                                                  strict=True)) + ")"
        y = series.setdefault(label, [float("nan")] * len(xs))
        v = r[value]
        y[xs.index(r["n_splines"])] = float("nan") if v is None else float(v)
    return xs, dict(sorted(series.items()))


def plot_first(table: Sequence[dict], path: str) -> None:
    """Fig. 4 (a)-(d) from :func:`first_table` rows."""
    keys = ("task", "limit1_pct", "limit2_pct", *_CONFIG)
    jobs = table[0]["jobs"] if table else ""
    starts = sorted({r["starts"] for r in table})
    panels = []
    for value, title, ylabel, hline in (
            ("wall_clock_s", f"(a) computation time for {'/'.join(map(str, starts))} "
                             f"optimisations ({jobs} jobs)", "wall-clock time (s)", None),
            ("success_rate_pct", "(b) successful optimisations", "success rate (%)", None),
            ("mean_T_ratio", "(c) mean T / time-optimal T", "T / T_bang-bang", 1.0),
            ("min_T_ratio", "(d) min T / time-optimal T", "T / T_bang-bang", 1.0)):
        xs, series = _series(table, value, keys)
        panels.append({"title": title, "ylabel": ylabel, "x": xs, "series": series,
                       "hline": hline})
    bar_panels(path, panels, "number of splines n",
               "First analysis (Gallant & Gosselin 2016, Fig. 4)")


def _write_outputs(directory: str, table: list[dict], csv_name: str, columns, plot,
                   fig_name: str) -> list[dict]:
    """The CSV of ``table`` and, if it has rows, its figure, into ``directory``."""
    write_csv(os.path.join(directory, csv_name), columns, table)
    if table:
        plot(table, os.path.join(directory, fig_name))
    return table


def write_first(store: Store, directory: str) -> list[dict]:
    """Write ``first.csv`` and ``fig4.png`` into ``directory``; returns the table."""
    return _write_outputs(directory, first_table(store), "first.csv", FIRST_COLUMNS,
                          plot_first, "fig4.png")


# ---------------------------------------------------------------- second analysis
def second_table(store: Store) -> list[dict]:
    """One dict per (variant, task, n, seed, init, solver, N): the lowest level reached,
    and (seeded runs) the limit scale of the effort seed and of the bound."""
    from .protocol import LEVELS_JOINT1, MAX_FAILURES_KEY, candidates, level_limits

    cap = int(store.setting(MAX_FAILURES_KEY, 200))
    groups: dict[tuple, list[dict]] = {}
    for analysis in ("second", "second-continuation"):
        for r in store.rows(analysis):
            key = (analysis, r["task"], r["n_splines"], *(r[c] for c in _CONFIG))
            groups.setdefault(key, []).append(r)
    clocks = {("second",) + k: v for k, v in store.wall_clock("second").items()}
    clocks |= {("second-continuation",) + k: v
               for k, v in store.wall_clock("second-continuation").items()}
    efforts = store.effort_seeds()
    out = []
    for key in sorted(groups):
        rows = groups[key]
        analysis, task, n, seed, init, solver, n_points = key
        by_level: dict[int, dict[int, dict]] = {}
        for r in rows:
            by_level.setdefault(r["level"], {})[r["start_index"]] = r
        lowest, t_low, win_index, stopped, complete = None, None, None, None, True
        for level in range(len(LEVELS_JOINT1)):
            here = by_level.get(level, {})
            order = candidates(analysis, level, cap, init)
            win = next((here[i] for i in order if i in here
                        and here[i]["outcome"] == "feasible"), None)
            if win is not None:
                lowest, t_low, win_index = level, win["duration"], win["start_index"]
                continue
            stopped = level
            # the seeded candidates (-2, -3) exist only where they apply
            complete = all(i in here for i in order if i >= -1)
            break
        l1, l2 = level_limits(lowest) if lowest is not None else (None, None)
        eff = next((e for k, e in efforts.items() if k[:5] == (task, n, seed, solver,
                                                                n_points)), None)
        bound = store.setting(BOUND_KEY + task)
        out.append({
            "analysis": analysis, "task": task, "n_splines": n, "seed": seed, "init": init,
            "solver": solver, "n_points": n_points, "max_failures": cap,
            "lowest_level": lowest, "lowest_limit1_pct": l1, "lowest_limit2_pct": l2,
            "stopped_at_level": stopped, "complete": complete, "starts": len(rows),
            "feasible_T_at_lowest_s": t_low, "winner_index": win_index,
            "effort_seed_pct": (100.0 * eff["limit_scale"] if init == "seeded" and eff
                                and eff["success"] else None),
            "bound_pct": (100.0 * bound["limit_scale"] if init == "seeded" and bound
                          else None),
            "cpu_time_s": sum(r["wall_time_s"] or 0.0 for r in rows),
            "wall_clock_s": clocks.get((analysis, task, n, seed, init, solver, n_points)),
        })
    return out


def plot_second(table: Sequence[dict], path: str) -> None:
    """Fig. 6: per task, the lowest joint-1 limit reached (% of static effort) against n,
    for each variant and initialisation, with the seeded runs' effort seed (the least
    limit scale of a smooth trajectory on n splines) and the bound over any torque
    history."""
    from ..display.plotting import _mpl, save_figure

    plt = _mpl()
    tasks = sorted({r["task"] for r in table})
    cols = 2 if len(tasks) > 1 else 1
    rows_ = -(-len(tasks) // cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(6.5 * cols, 4.2 * rows_), squeeze=False,
                             layout="constrained")
    names = {"second": "plain", "second-continuation": "warm start"}
    for ax, task in zip(axes.ravel(), tasks, strict=False):
        sub = [r for r in table if r["task"] == task]
        for key in sorted({(r["init"], r["analysis"]) for r in sub}):
            pts = sorted((r["n_splines"], r["lowest_limit1_pct"]) for r in sub
                         if (r["init"], r["analysis"]) == key)
            ax.plot([p[0] for p in pts], [float("nan") if p[1] is None else p[1] for p in pts],
                    marker="o", ms=3.5, label=f"{key[0]}, {names[key[1]]}")
        eff = sorted({(r["n_splines"], r["effort_seed_pct"]) for r in sub
                      if r["effort_seed_pct"] is not None})
        if eff:
            ax.plot([e[0] for e in eff], [e[1] for e in eff], color="0.35", lw=1, ls="--",
                    label="least smooth effort on n splines")
        bound = next((r["bound_pct"] for r in sub if r["bound_pct"] is not None), None)
        if bound is not None:
            ax.axhline(bound, color="k", lw=1, ls=":",
                       label=f"bound, any torque history ({bound:.1f} %)")
        ax.set_title(task)
        ax.set_xlabel("number of splines n")
        ax.set_ylabel("lowest joint 1 limit (% of static; joint 2 = 1.5 x)")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(tasks):]:
        ax.set_visible(False)
    fig.suptitle("Second analysis (Gallant & Gosselin 2016, Fig. 6): lower is better")
    save_figure(fig, path)


def write_second(store: Store, directory: str) -> list[dict]:
    """Write ``second.csv`` and ``fig6.png`` into ``directory``; returns the table."""
    return _write_outputs(directory, second_table(store), "second.csv", SECOND_COLUMNS,
                          plot_second, "fig6.png")


def plot_all(directory: str) -> list[str]:
    """Redraw every CSV and figure of ``directory`` from its database; returns paths."""
    written = []
    with Store(directory, read_only=True) as store:
        if store.count("first"):
            write_first(store, directory)
            written += ["first.csv", "fig4.png"]
        if store.count("second") or store.count("second-continuation"):
            write_second(store, directory)
            written += ["second.csv", "fig6.png"]
    if not written:
        raise ValueError(f"{directory}: the analysis database has no rows to plot")
    return [os.path.join(directory, p) for p in written]

"""Sweeps: one base scenario, some of its keys varied, every combination run in batches.

A sweep file (TOML)::

    [sweep]
    scenario = "../power_grasp_cylinder.toml"   # the base scenario, relative to this file
    batch = 64                                  # simulations per batch (default 64)
    threads = 0                                 # MuJoCo threads per batch (default 0: all cores)

    [vary]                                      # dotted keys of the base scenario, each a list
    "object.mass" = [0.1, 0.2, 0.5]
    "scenario.seed" = [0, 1, 2]

The sweep is the Cartesian product of the lists (here 9 variants). Listed cases instead, or as well::

    [[case]]                                    # one variant: dotted keys, one value each
    "perception.position_error" = [0.01, 0.0]
    [[case]]
    "perception.yaw_error" = 0.26

make one variant each (times the product of ``[vary]``, if there is one); a key a case leaves
alone keeps the base's value (and results.csv shows it). Every variant is validated and
planned as a scenario would be before anything runs; one refused variant refuses the sweep.
Variants run in batches of ``batch`` simulations of one ``mujoco.batch.Batch`` (those whose models
share a layout), through the same controller as ``handsim run``: a row equals the single run of
its variant.

``handsim sweep SWEEP.toml --out DIR`` writes ``DIR/results.csv`` (a row per variant, written as
batches finish), ``DIR/sweep.json`` (the sweep, versions, counts, timing), ``DIR/success.png`` and,
with ``--record``, recordings under ``DIR/recordings/``.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import io
import itertools
import json
import os
import platform
import signal
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handsim.config.scenario import Scenario, read_toml, scenario_from_tables
from handsim.config.schema import Field as _Field
from handsim.config.schema import validate
from handsim.errors import EXIT_INTERRUPTED, HandsimError, Interrupted, ScenarioError, catching_signals
from handsim.io.output import atomic_write_json, check_output, prepare_output

__all__ = ["Sweep", "load_sweep", "run_sweep", "SweepOutcome", "RESULTS", "COLUMNS"]

RESULTS = "results.csv"
SWEEP_JSON = "sweep.json"
PLOT = "success.png"
#: The metric columns of results.csv, after the index and the varied keys.
COLUMNS = ("ok", "reasons", "lift_m", "slip_m", "slip_during_lift_m", "max_penetration_m", "coupling_max_error_rad",
           "ik_unconverged", "sim_s", "rotation_during_hold_rad", "perturbation_worst_displacement_m",
           "perturbation_worst_rotation_rad", "contacts_distal", "contacts_proximal_or_middle", "contacts_palm",
           "fingers_without_contact")
_LINKS = {"distal": "contacts_distal", "middle": "contacts_proximal_or_middle", "proximal": "contacts_proximal_or_middle",
          "metacarpal": "contacts_proximal_or_middle", "palm": "contacts_palm"}


def _contact_counts(per_link: dict[str, int]) -> dict[str, int]:
    """Contacts at the end of the hold, by the kind of link (its body name's last word)."""
    out = {c: 0 for c in set(_LINKS.values())}
    for link, n in per_link.items():
        out[_LINKS.get(link.rsplit("_", 1)[-1], "contacts_proximal_or_middle")] += n
    return out

_SCHEMA = {"sweep": {
    "scenario": _Field("string", doc="the base scenario, relative to the sweep file"),
    "batch": _Field("integer", 64, doc="simulations per batch"),
    "threads": _Field("integer", 0, doc="MuJoCo threads per batch, 0: all cores"),
}}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its base scenario, the varied keys and every variant."""

    path: Path
    base: Path
    batch: int
    threads: int
    keys: tuple[str, ...]
    values: tuple[tuple[Any, ...], ...]  # each variant's values of ``keys``
    scenarios: tuple[Scenario, ...]
    fingerprint: str  # of the sweep file and the base scenario: what --resume checks

    def __len__(self) -> int:
        return len(self.scenarios)

    def label(self, i: int) -> str:
        return ", ".join(f"{k} = {_show(v)}" for k, v in zip(self.keys, self.values[i]))


def _show(v: Any) -> str:
    return json.dumps(v) if not isinstance(v, str) else repr(v)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file and every variant it makes.

    Raises:
        ScenarioError: the sweep file, its base scenario, a dotted key or a variant is refused;
            the message names the variant and the key.
    """
    p, raw = read_toml(path)
    for table in raw:
        if table not in ("sweep", "vary", "case"):
            raise ScenarioError(f"{p}: unknown table [{table}] (a sweep has [sweep], [vary] and [[case]])")
    head = validate(str(p), {"sweep": raw.get("sweep", {})}, _SCHEMA)["sweep"]
    if head["batch"] < 1:
        raise ScenarioError(f"{p}: [sweep] batch must be >= 1, got {head['batch']}")
    if head["threads"] < 0:
        raise ScenarioError(f"{p}: [sweep] threads must be >= 0 (0: all cores), got {head['threads']}")
    base = (p.parent / head["scenario"]).resolve()
    if not base.is_file():
        raise ScenarioError(f"{p}: [sweep] scenario {head['scenario']!r} does not exist (looked for {base})")
    base_path, base_raw = read_toml(base)
    first = scenario_from_tables(base_path, base_raw)  # the base itself must be valid
    from handsim.tasks import KINDS

    kind = KINDS[first.kind]
    if not kind.batched:
        batched = ", ".join(repr(k) for k, v in KINDS.items() if v.batched)
        raise ScenarioError(f"{p}: the base scenario is of kind {first.kind!r}; sweeps run the kinds {batched}")
    vary, cases = raw.get("vary", {}), raw.get("case")
    listed = cases is None or (isinstance(cases, list) and cases and all(isinstance(c, dict) and c for c in cases))
    if not isinstance(vary, dict) or not listed:
        raise ScenarioError(f"{p}: [vary] is a table of dotted keys, each a list of values, and each [[case]] a "
                            'table of dotted keys and one value each, e.g. [[case]] "perception.yaw_error" = 0.26')
    if not vary and cases is None:
        raise ScenarioError(f"{p}: missing the [vary] table: dotted keys of the base scenario, each a list of values, "
                            'e.g. "object.mass" = [0.1, 0.2] (or [[case]] tables, one variant each)')
    cases = cases or [{}]  # no cases: the product of [vary] alone
    case_keys = list(dict.fromkeys(k for c in cases for k in c))
    for key in case_keys:
        _check_key(p, "[[case]]", key, kind.schema)
    for key in vary:
        _check_key(p, "[vary]", key, kind.schema)
    for key in vary:
        if key in case_keys:
            raise ScenarioError(f"{p}: [vary] {key!r} is also set by a [[case]]; set it in one place")
        if not isinstance(vary[key], list) or not vary[key]:
            raise ScenarioError(f"{p}: [vary] {key!r} must be a non-empty list of values, got {vary[key]!r}")
    keys = (*case_keys, *vary)
    edits = [{**c, **dict(zip(vary, combo))} for c in cases for combo in itertools.product(*vary.values())]
    scenarios, values = [], []
    for i, edit in enumerate(edits):
        doc = copy.deepcopy(base_raw)
        for key, value in edit.items():
            table, _, name = key.partition(".")
            doc.setdefault(table, {})[name] = value
        label = ", ".join(f"{k} = {_show(v)}" for k, v in edit.items())
        s = scenario_from_tables(base_path, doc, source=f"{p}: variant {i} ({label})")
        scenarios.append(s)
        values.append(tuple(edit[k] if k in edit else _base_value(s, k) for k in keys))
    digest = hashlib.sha256(p.read_bytes() + b"\0" + base.read_bytes()).hexdigest()[:16]
    return Sweep(p, base, head["batch"], head["threads"], keys, tuple(values), tuple(scenarios), digest)


def _check_key(p: Path, where: str, key: str, schema: Mapping[str, Mapping[str, Any]]) -> None:
    """A varied dotted key must name a key of the base scenario's kind (the nearest one suggested)."""
    table, _, name = key.partition(".")
    if table not in schema or name not in schema[table]:
        allowed = ", ".join(f"{t}.{k}" for t, fields in schema.items() for k in fields)
        import difflib

        near = difflib.get_close_matches(key, allowed.split(", "), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ScenarioError(f"{p}: {where} unknown key {key!r}{hint} (allowed: {allowed})")


def _base_value(s: Scenario, key: str) -> Any:
    """A key a [[case]] leaves alone: the variant's value (the base's, defaults filled in), as TOML has it."""
    table, _, name = key.partition(".")
    v = getattr(getattr(s.config, table), name)
    return list(v) if isinstance(v, tuple) else v


# -- running -------------------------------------------------------------------------------------
@dataclass
class SweepOutcome:
    out_dir: Path
    rows: list[dict[str, Any]]
    exit_code: int
    interrupted: bool


def _row(sweep: Sweep, i: int, outcome: Any) -> dict[str, Any]:
    m = outcome.metrics
    row: dict[str, Any] = {"index": i}
    for k, v in zip(sweep.keys, sweep.values[i]):
        row[k] = json.dumps(v) if isinstance(v, list) else v
    row.update({"ok": bool(outcome.ok), "reasons": "; ".join(outcome.reasons), "lift_m": m["lift_m"],
                "slip_m": m["slip_during_hold_m"], "slip_during_lift_m": m["slip_during_lift_m"],
                "max_penetration_m": m["max_penetration_m"],
                "coupling_max_error_rad": max(m["coupling_max_error_rad"].values()),
                "ik_unconverged": m["ik_unconverged"], "sim_s": outcome.sim_s,
                "rotation_during_hold_rad": m.get("rotation_during_hold_rad")})
    tested = [r for r in (m.get("perturbation") or {}).values() if isinstance(r, dict) and "displacement_m" in r]
    row["perturbation_worst_displacement_m"] = max((r["displacement_m"] for r in tested), default=None)
    row["perturbation_worst_rotation_rad"] = max((r["rotation_rad"] for r in tested), default=None)
    row.update(_contact_counts(m.get("contacts_per_link") or {}))
    row["fingers_without_contact"] = len(m.get("fingers_without_contact") or [])
    return row


def _write_rows(path: Path, sweep: Sweep, rows: dict[int, dict[str, Any]]) -> None:
    """Rewrite results.csv atomically with every finished row, by index."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["index", *sweep.keys, *COLUMNS], lineterminator="\n")
    w.writeheader()
    for i in sorted(rows):
        w.writerow(rows[i])
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_text(buf.getvalue())
    os.replace(tmp, path)


def _read_rows(path: Path, sweep: Sweep) -> dict[int, dict[str, Any]]:
    """The finished rows of an earlier, interrupted run of the same sweep (for --resume)."""
    if not path.is_file():
        return {}
    rows = {}
    with path.open(newline="") as f:
        for r in csv.DictReader(f):
            row: dict[str, Any] = {"index": int(r["index"])}
            for k in sweep.keys:
                row[k] = r[k]
            for c in COLUMNS:
                v = r[c]
                row[c] = v == "True" if c == "ok" else (v if c == "reasons" else (None if v == "" else float(v)))
            for c in ("ik_unconverged", "contacts_distal", "contacts_proximal_or_middle", "contacts_palm",
                      "fingers_without_contact"):
                row[c] = int(row[c]) if row[c] is not None else 0
            rows[row["index"]] = row
    for k in rows:  # the same sweep: the variant values agree
        expect = {key: (json.dumps(v) if isinstance(v, list) else v) for key, v in zip(sweep.keys, sweep.values[k])}
        if any(str(expect[key]) != str(rows[k][key]) for key in sweep.keys):
            raise HandsimError(f"{path} holds rows of another sweep (row {k} differs); use --force to start again")
    return rows


def chunks(sweep: Sweep, variants: Sequence[Any], todo: Sequence[int]) -> list[list[int]]:
    """The variants still to run, grouped by what can share a batch, in batches of ``sweep.batch``."""
    groups: dict[tuple, list[int]] = {}
    for i in todo:
        groups.setdefault(variants[i].batch_key(), []).append(i)
    out = []
    for idx in groups.values():
        out += [idx[j : j + sweep.batch] for j in range(0, len(idx), sweep.batch)]
    return out


def run_sweep(path: str | Path, out_dir: str | Path, engine: str = "local", address: str | None = None,
              record: str = "none", force: bool = False, resume: bool = False, show_progress: bool | None = None,
              on_batch: Callable[[int], None] | None = None) -> SweepOutcome:
    """Run a sweep; see the module docstring for what it writes.

    Args:
        engine: "local" (batches in this process) or "ray" (batches as Ray tasks).
        address: with "ray": a running cluster ("auto", or host:port); None starts a local one.
        record: which variants get a recording: "none", "failed" or "all".
        force, resume: what to do with an existing ``out_dir``.
        on_batch: called with the number of finished rows after each batch (tests).

    Raises:
        ScenarioError, OutputError, HandsimError: bad input, before anything runs.
    """
    if engine not in ("local", "ray"):
        raise HandsimError(f"--engine must be 'local' or 'ray', got {engine!r}")
    if record not in ("none", "failed", "all"):
        raise HandsimError(f"--record must be one of 'none', 'failed', 'all', got {record!r}")
    if force and resume:
        raise HandsimError("--force and --resume exclude each other: start again, or continue")
    flag: list[int] = []
    with catching_signals(flag):
        return _run(path, out_dir, engine, address, record, force, resume, show_progress, on_batch, flag)


def _run(path: str | Path, out_dir: str | Path, engine: str, address: str | None, record: str, force: bool,
         resume: bool, show_progress: bool | None, on_batch: Callable[[int], None] | None,
         flag: list[int]) -> SweepOutcome:
    from handsim.io.progress import Progress

    t_setup = time.perf_counter()
    sweep = load_sweep(path)
    out = Path(out_dir)
    previous: dict[int, dict[str, Any]] = {}
    if resume and out.is_dir() and (out / SWEEP_JSON).is_file():
        info = json.loads((out / SWEEP_JSON).read_text())
        if info.get("fingerprint") != sweep.fingerprint:
            raise HandsimError(f"{out} holds the results of another sweep (or an edited one); use --force to start again")
        previous = _read_rows(out / RESULTS, sweep)
    else:
        check_output(out, force or resume)
    runner = _engine(engine, address)
    variants = runner.plan(sweep)  # validates and plans every variant: a refusal ends the sweep here
    if flag:
        raise Interrupted(flag[0])
    out = prepare_output(out, True if (force or resume) else False)
    setup_s = time.perf_counter() - t_setup
    rows = dict(previous)
    todo = [i for i in range(len(sweep)) if i not in rows]
    batches = chunks(sweep, variants, todo)
    info = _info(sweep, engine, record, setup_s)
    atomic_write_json(out / SWEEP_JSON, info)
    _write_rows(out / RESULTS, sweep, rows)
    progress = Progress(len(todo), f"sweep {sweep.path.name}", enabled=show_progress, eta=True)
    t0 = time.perf_counter()
    interrupted = False
    try:
        base = len(rows) - len(previous)

        def within(fraction: float, size: int) -> None:  # the batch in progress, by its ticks
            progress.update(base + fraction * size)

        for done_rows in runner.run(sweep, variants, batches, check=lambda: _check(flag), within=within):
            rows.update(done_rows)
            _write_rows(out / RESULTS, sweep, rows)
            base = len(rows) - len(previous)
            progress.update(base)
            if on_batch is not None:
                on_batch(len(rows))
            _check(flag)
    except Interrupted:
        interrupted = True
    finally:
        progress.close()
        runner.close()
    wall = time.perf_counter() - t0
    exit_code = EXIT_INTERRUPTED[signal.Signals(flag[0])] if (interrupted or flag) else 0
    if not interrupted and not flag:
        _recordings(sweep, out, record, rows, flag)
        _plot(sweep, rows, out / PLOT)
    info.update(_counts(sweep, rows), wall_s=wall, interrupted=bool(interrupted or flag),
                simulated_s=sum(float(r["sim_s"]) for r in rows.values() if r["sim_s"] is not None))
    atomic_write_json(out / SWEEP_JSON, info)
    return SweepOutcome(out, [rows[i] for i in sorted(rows)], exit_code, bool(interrupted or flag))


def _check(flag: list[int]) -> None:
    if flag:
        raise Interrupted(flag[0])


def _info(sweep: Sweep, engine: str, record: str, setup_s: float) -> dict[str, Any]:
    import mujoco
    import numpy as np

    from handsim import __version__

    return {"sweep_file": str(sweep.path), "base_scenario": str(sweep.base), "fingerprint": sweep.fingerprint,
            "vary": {k: sorted({_show(v[j]) for v in sweep.values}, key=str) for j, k in enumerate(sweep.keys)},
            "variants": len(sweep), "batch": sweep.batch, "threads": sweep.threads or os.cpu_count(), "engine": engine,
            "record": record, "setup_s": setup_s,
            "versions": {"handsim": __version__, "python": platform.python_version(), "mujoco": mujoco.__version__,
                         "numpy": np.__version__}}


def _counts(sweep: Sweep, rows: dict[int, dict[str, Any]]) -> dict[str, Any]:
    ok = sum(1 for r in rows.values() if r["ok"])
    return {"finished": len(rows), "ok": ok, "failed": len(rows) - ok, "not_run": len(sweep) - len(rows)}


def _recordings(sweep: Sweep, out: Path, record: str, rows: dict[int, dict[str, Any]], flag: list[int]) -> None:
    """Recordings of the chosen variants: each the single run of its variant (the same physics)."""
    if record == "none":
        return
    from handsim.runner import run_scenario

    for i in sorted(rows):
        if record == "all" or not rows[i]["ok"]:
            _check(flag)
            target = out / "recordings" / f"{i:04d}"
            if (target / "summary.json").is_file():
                continue
            run_scenario(sweep.scenarios[i], target, force=True, show_progress=False)


def _plot(sweep: Sweep, rows: dict[int, dict[str, Any]], path: Path) -> None:
    """Success and the lift against the varied keys: a grid for two keys, one panel per key else."""
    import numpy as np
    from matplotlib.figure import Figure  # no pyplot: a file, not a window, and half the import

    labels = [[_show(v[j]) for v in sweep.values] for j in range(len(sweep.keys))]
    ok = np.array([rows[i]["ok"] if i in rows else np.nan for i in range(len(sweep))], dtype=float)
    lift = np.array([rows[i]["lift_m"] if i in rows else np.nan for i in range(len(sweep))], dtype=float)
    if len(sweep.keys) == 2:
        xs, ys = list(dict.fromkeys(labels[0])), list(dict.fromkeys(labels[1]))
        grid = np.full((len(ys), len(xs)), np.nan)
        text = [["" for _ in xs] for _ in ys]
        for i in range(len(sweep)):
            r, c = ys.index(labels[1][i]), xs.index(labels[0][i])
            grid[r, c] = ok[i]
            text[r][c] = f"{lift[i] * 100:.1f} cm"
        fig = Figure(figsize=(1.4 + 1.2 * len(xs), 1.2 + 0.7 * len(ys)))
        ax = fig.subplots()
        ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        for r in range(len(ys)):
            for c in range(len(xs)):
                ax.text(c, r, text[r][c], ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(xs)), xs, fontsize=8)
        ax.set_yticks(range(len(ys)), ys, fontsize=8)
        ax.set_xlabel(sweep.keys[0])
        ax.set_ylabel(sweep.keys[1])
        ax.set_title(f"{sweep.path.name}: ok (green) or not, and the lift", fontsize=9)
    else:
        fig = Figure(figsize=(4.2 * len(sweep.keys), 3.2))
        axes = fig.subplots(1, len(sweep.keys), squeeze=False)
        for j, key in enumerate(sweep.keys):
            ax = axes[0, j]
            xs = list(dict.fromkeys(labels[j]))
            rate = [np.nanmean([ok[i] for i in range(len(sweep)) if labels[j][i] == x]) for x in xs]
            mean_lift = [np.nanmean([lift[i] for i in range(len(sweep)) if labels[j][i] == x]) for x in xs]
            ax.bar(range(len(xs)), rate, color="tab:green", alpha=0.6, label="success rate")
            ax.set_ylim(0, 1.05)
            ax.set_xticks(range(len(xs)), xs, fontsize=8, rotation=30)
            ax.set_xlabel(key)
            ax.set_ylabel("success rate")
            twin = ax.twinx()
            twin.plot(range(len(xs)), np.array(mean_lift) * 100, "o-", color="tab:blue", label="mean lift")
            twin.set_ylabel("mean lift [cm]")
        fig.suptitle(f"{sweep.path.name}: {int(np.nansum(ok))} of {int(np.sum(~np.isnan(ok)))} ok", fontsize=9)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.partial.png")
    fig.savefig(tmp, dpi=110, format="png")
    os.replace(tmp, path)


# -- engines -------------------------------------------------------------------------------------
class _Local:
    """Batches in this process, one after another (each batch threaded by MuJoCo)."""

    def plan(self, sweep: Sweep) -> list[Any]:
        from handsim.tasks import KINDS

        out = []
        for i, s in enumerate(sweep.scenarios):
            try:
                out.append(KINDS[s.kind].variant(s))
            except ScenarioError as exc:  # planning refused it: name the variant
                raise ScenarioError(f"{sweep.path}: variant {i} ({sweep.label(i)}) is refused: {exc}") from exc
        return out

    def run(self, sweep: Sweep, variants: Sequence[Any], batches: list[list[int]], check: Callable[[], None],
            within: Callable[[float, int], None] | None = None) -> Iterator[dict[int, dict[str, Any]]]:
        from handsim.grasp import GraspBatch

        for idx in batches:
            def ticked(fraction: float, size: int = len(idx)) -> None:
                if within is not None:
                    within(fraction, size)

            outcomes = GraspBatch([variants[i] for i in idx], threads=sweep.threads).run(check=check, on_tick=ticked)
            yield {i: _row(sweep, i, o) for i, o in zip(idx, outcomes)}

    def close(self) -> None:
        pass


def _engine(name: str, address: str | None) -> Any:
    if name == "local":
        return _Local()
    from handsim.sweep.ray_engine import RayEngine

    return RayEngine(address)

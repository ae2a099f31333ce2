"""Sweeps on Ray: ``python -m wisemove.sweep SWEEP.json --out DIR [--address ADDR]``.

A sweep file names what to train (options, with and/or without the additional LTL,
trials or explicit seeds, steps, DdpgConfig overrides and a grid of them) and how
to evaluate (episodes, seed), and the training profile (``verdict``, the default of
``wisemove reproduce table2``, or ``shaped``); ``--trials`` and ``--profile``
override the file's. See ``wisemove._sweep_plan`` and docs/sweeps.md. Each
training run (one Table 2 trial: train, then evaluate) is one Ray task; the results
are gathered into the JSON and the table of ``wisemove reproduce table2`` (both
made by the command's Rust code, through the native module), so a sweep of the
Table 2 protocol prints Table 2 with the same numbers, line for line.

Without ``--address`` Ray is started locally on the machine's cores; with it the
sweep joins that cluster (``DIR`` must then be on a filesystem every node sees). A
task whose worker dies is retried and resumes from its checkpoint; a re-run skips
finished runs; a re-run of another sweep into the same ``DIR`` is refused.

Needs Ray: ``pip install 'wisemove[sweep]'``.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import time
from typing import Any

from . import _wisemove
from ._sweep_plan import (
    CHART_FILE,
    PROFILES,
    RESULTS_FILE,
    TABLE_FILE,
    Run,
    Sweep,
    SweepError,
    finished_success,
    load,
    override,
    prepare_out,
    write_json,
)
from ._sweep_task import attempts, run_trial

__all__ = ["SweepError", "main", "run_sweep"]

#: Seconds between progress lines (``WISEMOVE_PROGRESS_EVERY`` overrides).
PROGRESS_EVERY = 5.0


class _Parser(argparse.ArgumentParser):
    """Argument errors raise ``SweepError`` (exit code 2, nothing on stdout)."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        raise SweepError(message)


def _parser() -> _Parser:
    p = _Parser(
        prog="python -m wisemove.sweep",
        description="Run a sweep of low-level training runs (Table 2 trials) on Ray; "
        "print the table beside the paper's and write DIR/table2.json.",
    )
    p.add_argument("sweep", metavar="SWEEP.json", help="the sweep file (see docs/sweeps.md)")
    p.add_argument("--out", metavar="DIR", required=True, help="output directory (new, empty, or this sweep's to resume); on a cluster, a filesystem every node sees")
    p.add_argument("--address", metavar="ADDR", help="join the Ray cluster at ADDR (host:port of its head); default: start Ray locally")
    p.add_argument("--num-cpus", type=int, metavar="N", help="CPUs of the local Ray (default: the machine's cores); not with --address")
    p.add_argument("--trials", type=int, metavar="N", help="trials per cell, over the sweep file's train.trials (e.g. 100, the paper's)")
    p.add_argument("--profile", choices=PROFILES, help="training profile, over the sweep file's train.profile (default verdict, as `wisemove reproduce table2`)")
    p.add_argument("--checkpoint-every", type=int, default=10_000, metavar="STEPS", help="checkpoint interval of each training run [environment steps] (default 10000); results do not depend on it")
    p.add_argument("--max-retries", type=int, default=3, metavar="N", help="retries of a task whose worker or node died (default 3)")
    return p


def _check_address(address: str) -> None:
    if address == "auto" or "://" in address:
        return
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise SweepError(f"--address {address}: must be HOST:PORT (the Ray head's GCS address)")
    try:
        with socket.create_connection((host, int(port)), timeout=5):
            pass
    except OSError as e:
        raise SweepError(f"--address {address}: no Ray head answers there: {e.strerror or e}") from None


def _scores(run: Run) -> tuple[float, float | None]:
    """The additional-LTL violations (%) of a finished run's evaluation, and the
    episodes that failed by waiting (%; ``None`` for an evaluation without failure
    classes), as ``wisemove reproduce table2`` reads them."""
    with open(os.path.join(run.dir, "evaluation.json"), encoding="utf-8") as f:
        ev = json.load(f)
    waited = ev.get("failures", {}).get("waited")
    share = None if waited is None else 100.0 * waited / max(int(ev.get("episodes", 0)), 1)
    return float(ev.get("additional_ltl_violation", 0.0)), share


def _row(
    sweep: Sweep, runs: list[Run], success: dict[str, float], point: int, ltl: bool
) -> list[tuple[str, list[float], list[float], list[float | None]]]:
    """A row of the table at a grid point: per option with runs, its trials'
    success, additional-LTL violations and waited shares (%), in trial order."""
    row = []
    for option in sweep.options:
        cell_runs = [r for r in runs if r.point == point and r.additional_ltl == ltl and r.option == option]
        if cell_runs:
            scores = [_scores(r) for r in cell_runs]
            row.append((option, [success[r.name] for r in cell_runs], [v for v, _ in scores], [w for _, w in scores]))
    return row


def point_documents(sweep: Sweep, runs: list[Run], success: dict[str, float], wall: float) -> list[dict[str, Any]]:
    """Per grid point (one without a grid), the document of ``wisemove reproduce
    table2`` of its runs, made by the Rust code the command runs."""
    return [
        _wisemove.table2_document(
            _row(sweep, runs, success, g, True),
            _row(sweep, runs, success, g, False),
            sweep.steps,
            sweep.episodes,
            sweep.trials,
            sweep.seed,
            sweep.eval_seed,
            sweep.profile,
            wall,
        )
        for g in range(len(sweep.configs))
    ]


def table_document(sweep: Sweep, points: list[dict[str, Any]]) -> dict[str, Any]:
    """The JSON of the sweep's results from its ``point_documents``:
    ``wisemove reproduce table2``'s document without a grid; with one, an entry
    per grid point under ``points``; then the sweep's ``ddpg`` (and ``seeds``)."""
    if not sweep.grid:
        doc = dict(points[0])
    else:
        settings = {k: v for k, v in points[0].items() if k not in ("table", "with", "without")}
        doc = {
            "table": 2,
            "grid": sweep.grid,
            "points": [
                {"point": point, "ddpg": sweep.overrides[g], "with": p["with"], "without": p["without"]}
                for g, (point, p) in enumerate(zip(sweep.points, points))
            ],
            **settings,
        }
    doc["ddpg"] = sweep.ddpg
    if sweep.seeds is not None:
        doc["seeds"] = sweep.seeds
    return doc


def format_table(sweep: Sweep, points: list[dict[str, Any]], trained: int, cached: int) -> str:
    """The table as ``wisemove reproduce table2`` prints it (the Rust code's text;
    a row per grid point and setting when there is a grid), the paper's numbers
    beside it."""
    if not sweep.grid:
        return _wisemove.table2_text(points[0], trained, cached)
    labels = [" ".join(f"{k}={json.dumps(v)}" for k, v in p.items()) for p in sweep.points]
    return _wisemove.table2_grid_text(
        list(zip(labels, points)), trained, cached
    )


class _Progress:
    """Progress lines on stderr: runs done / running / failed / queued, retries,
    the rate and the time left."""

    def __init__(self, total: int, cached: int) -> None:
        self.start = time.monotonic()
        self.total = total
        self.cached = cached
        self.every = PROGRESS_EVERY
        env = os.environ.get("WISEMOVE_PROGRESS_EVERY")
        if env:
            try:
                self.every = max(0.0, float(env))
            except ValueError:
                pass
        self.last = 0.0

    def due(self) -> bool:
        """Whether a line is due (the counts are read only then: they read a file
        per pending run)."""
        return time.monotonic() - self.last >= self.every

    def line(self, done: int, running: int, failed: int, retried: int) -> None:
        now = time.monotonic()
        self.last = now
        elapsed = now - self.start
        fresh = done - self.cached
        left = self.total - done - failed
        if left == 0:
            eta = "0s"
        elif fresh > 0:
            eta = f"{left * elapsed / fresh:.0f}s"
        else:
            eta = "?"
        queued = max(0, left - running)
        print(
            f"[{elapsed:.0f}s] sweep: {done}/{self.total} runs done ({self.cached} already done), "
            f"{running} running, {failed} failed, {queued} queued, {retried} retried; ETA {eta}",
            file=sys.stderr,
            flush=True,
        )


def run_sweep(
    sweep_path: str,
    out: str,
    address: str | None = None,
    num_cpus: int | None = None,
    checkpoint_every: int = 10_000,
    max_retries: int = 3,
    trials: int | None = None,
    profile: str | None = None,
) -> tuple[dict[str, Any], str]:
    """Runs the sweep file at ``sweep_path`` into ``out`` (see the module docs),
    with ``trials`` and ``profile`` (when given) over the file's ``train.trials``
    and ``train.profile``;
    the results document (also written to ``out/table2.json``) and the printed
    table. Raises ``SweepError`` for bad input (before any work starts) and
    ``RuntimeError`` when runs failed."""
    start = time.monotonic()
    try:
        import ray
    except ImportError:
        raise SweepError(
            "wisemove.sweep needs Ray, which is not installed: pip install 'wisemove[sweep]'"
        ) from None
    if checkpoint_every < 1:
        raise SweepError(f"--checkpoint-every must be at least 1, got {checkpoint_every}")
    if max_retries < 0:
        raise SweepError(f"--max-retries must be at least 0, got {max_retries}")
    if num_cpus is not None and (num_cpus < 1 or address is not None):
        raise SweepError("--num-cpus must be at least 1 and is for a local Ray only (not with --address)")
    sweep = override(load(sweep_path), trials=trials, profile=profile)
    if address is not None:
        _check_address(address)
    prepare_out(out, sweep)
    runs = sweep.runs(out)
    results_path = os.path.join(out, RESULTS_FILE)
    previous: dict[str, dict[str, Any]] = {}
    try:
        with open(results_path, encoding="utf-8") as f:
            previous = {r["name"]: r for r in json.load(f).get("runs", [])}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        previous = {}
    records: dict[str, dict[str, Any]] = {}
    success: dict[str, float] = {}
    for r in runs:
        s = finished_success(r)
        if s is not None:
            success[r.name] = s
            records[r.name] = {**previous.get(r.name, {}), "success": s}
    cached = len(success)
    failed: dict[str, str] = {}

    def write_results() -> None:
        entries = []
        for r in runs:
            entry: dict[str, Any] = {
                "name": r.name,
                "point": r.point,
                "additional_ltl": r.additional_ltl,
                "option": r.option,
                "trial": r.trial,
                "seed": r.seed,
            }
            if r.name in records:
                entry.update(records[r.name])
                entry["attempts"] = attempts(r.dir)
            elif r.name in failed:
                entry["failed"] = failed[r.name]
            entries.append(entry)
        write_json(results_path, {"done": len(success), "failed": len(failed), "total": len(runs), "runs": entries})

    write_results()
    todo = [r for r in runs if r.name not in success]
    progress = _Progress(len(runs), cached)
    progress.line(len(success), 0, 0, 0)
    if todo:
        init: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is not None:
            init["address"] = address
        elif num_cpus is not None:
            init["num_cpus"] = num_cpus
        try:
            ray.init(**init)
        except Exception as e:  # Ray's connection and start-up errors have no common base
            raise RuntimeError(f"cannot start or join Ray ({address or 'local'}): {e}") from None
        try:
            task = ray.remote(run_trial).options(num_cpus=1, max_retries=max_retries, retry_exceptions=False)
            pending = {
                task.remote(
                    r.dir,
                    r.option,
                    r.additional_ltl,
                    sweep.steps,
                    r.seed,
                    sweep.episodes,
                    sweep.eval_seed,
                    r.config,
                    checkpoint_every,
                    sweep.profile,
                ): r
                for r in todo
            }
            last_write = 0.0
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=min(progress.every, 1.0) or 0.2)
                for ref in ready:
                    r = pending.pop(ref)
                    try:
                        out_of_task = ray.get(ref)
                    except Exception as e:  # a Ray task error wraps the run's own error
                        failed[r.name] = str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
                        print(f"sweep: run {r.name} failed: {failed[r.name]}", file=sys.stderr, flush=True)
                    else:
                        success[r.name] = float(out_of_task["success"])
                        records[r.name] = out_of_task
                if ready and (time.monotonic() - last_write >= 1.0 or not pending):
                    write_results()
                    last_write = time.monotonic()
                if progress.due() or not pending:
                    running = sum(1 for r in pending.values() if attempts(r.dir) > 0)
                    retried = sum(1 for r in todo if attempts(r.dir) > 1)
                    progress.line(len(success), running, len(failed), retried)
        finally:
            ray.shutdown()
    if failed:
        names = ", ".join(sorted(failed))
        raise RuntimeError(
            f"{len(failed)} of {len(runs)} runs failed ({names}); see {results_path}; "
            "a re-run of the same sweep retries them and keeps the finished ones"
        )
    points = point_documents(sweep, runs, success, time.monotonic() - start)
    doc = table_document(sweep, points)
    write_json(os.path.join(out, TABLE_FILE), doc)
    charts = []
    for g, point in enumerate(points):
        path = os.path.join(out, CHART_FILE) if not sweep.grid else os.path.join(out, f"point-{g}", CHART_FILE)
        _wisemove.table2_png(path, point)
        charts.append(path)
    text = format_table(sweep, points, len(runs) - cached, cached)
    print(f"wrote {os.path.join(out, TABLE_FILE)} and {', '.join(charts)}", file=sys.stderr)
    return doc, text


def main(argv: list[str] | None = None) -> int:
    """The command line: exit code 0 (done), 1 (runs failed, Ray unusable), 2 (bad
    input: nothing on stdout)."""
    # Ray prints its own messages (a retried task, a lost node) on stdout: while the
    # sweep runs, file descriptor 1 and sys.stdout go to stderr; stdout gets the table.
    try:
        args = _parser().parse_args(argv)  # --help goes to stdout
    except SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    sys.stdout.flush()
    saved_fd = os.dup(1)
    saved_stdout = sys.stdout
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    try:
        _, text = run_sweep(
            args.sweep,
            args.out,
            address=args.address,
            num_cpus=args.num_cpus,
            checkpoint_every=args.checkpoint_every,
            max_retries=args.max_retries,
            trials=args.trials,
            profile=args.profile,
        )
    except SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: a re-run of the same sweep continues where this one stopped", file=sys.stderr)
        return 130
    finally:
        sys.stdout.flush()
        os.dup2(saved_fd, 1)
        os.close(saved_fd)
        sys.stdout = saved_stdout
    print(text, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

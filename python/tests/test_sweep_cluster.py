"""A sweep on a two-node Ray cluster on this machine (a head and a worker node
started with `ray start` on 127.0.0.1, one CPU each, so that the runs land on
both): the worker node is killed mid-sweep (its processes, by PID), the runs it
held are retried on the head and resume from their checkpoints, and the sweep
ends with the results of an undisturbed run of the same sweep. The nodes the test
started are stopped by PID in the fixture's teardown, whatever happens."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from conftest import ROOT
from test_sweep import LOOPBACK_EXEC, NAMESPACES

ray = pytest.importorskip("ray", reason="wisemove[sweep] (ray) is not installed")

#: Bound of the whole test's waits [s].
DEADLINE = 420

SWEEP = {
    "seed": 5,
    "train": {
        "options": ["Stop", "Wait"],
        "additional_ltl": True,
        "trials": 2,
        "steps": 4000,
        "ddpg": {"learning_starts": 100},
    },
    "evaluate": {"episodes": 5},
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="utf-8") as f:
                stat = f.read()
        except OSError:
            continue
        ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
        tree.setdefault(ppid, []).append(int(entry))
    return tree


def _descendants(pid: int) -> list[int]:
    tree, out, todo = _children(), [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(tree.get(p, []))
    return out


def _kill_tree(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL the `ray start --block` process and every process under it."""
    for pid in _descendants(proc.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        pass


class Net:
    """The network namespace every process of the test runs in: one with only
    loopback, held by a sleeping process (when the machine allows one; else the
    machine's own network, where Ray still binds what --node-ip-address says)."""

    def __init__(self) -> None:
        self.holder = (
            subprocess.Popen(["unshare", "-n", sys.executable, "-c", LOOPBACK_EXEC, "sleep", "3600"])
            if NAMESPACES
            else None
        )
        if self.holder is not None:
            # wait until the holder runs `sleep` with loopback up
            end = time.monotonic() + 30
            while time.monotonic() < end:
                try:
                    if Path(f"/proc/{self.holder.pid}/comm").read_text().strip() == "sleep":
                        break
                except OSError:
                    pass
                time.sleep(0.05)

    def cmd(self, cmd: list[str]) -> list[str]:
        """`cmd` run in the namespace."""
        if self.holder is None:
            return cmd
        return ["nsenter", f"--net=/proc/{self.holder.pid}/ns/net", *cmd]

    def close(self) -> None:
        if self.holder is not None:
            self.holder.kill()
            self.holder.wait()


def _ray(net: Net, args: list[str], temp: Path) -> subprocess.Popen[bytes]:
    ray_bin = str(Path(sys.executable).with_name("ray"))
    return subprocess.Popen(
        net.cmd([ray_bin, "start", "--block", "--node-ip-address", "127.0.0.1", "--num-cpus", "1",
         "--disable-usage-stats", "--temp-dir", str(temp), *args]),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def _alive_nodes(net: Net, address: str) -> int:
    code = (
        "import ray; ray.init(address=%r, log_to_driver=False);"
        "print(sum(1 for n in ray.nodes() if n['Alive']))" % address
    )
    try:
        p = subprocess.run(net.cmd([sys.executable, "-c", code]), capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return 0
    return int(p.stdout.strip().splitlines()[-1]) if p.returncode == 0 and p.stdout.strip() else 0


@pytest.fixture
def cluster():
    # Ray's Unix socket paths must stay short: its temporary directories go in /tmp
    temp = Path(tempfile.mkdtemp(prefix="wm-ray-", dir="/tmp"))
    port = _free_port()
    address = f"127.0.0.1:{port}"
    started: list[subprocess.Popen[bytes]] = []
    net = Net()
    try:
        started.append(
            _ray(net, ["--head", "--port", str(port), "--include-dashboard", "false"], temp / "head")
        )
        end = time.monotonic() + 90
        while time.monotonic() < end:
            try:
                probe = subprocess.run(
                    net.cmd([sys.executable, "-c", f"import socket; socket.create_connection(('127.0.0.1', {port}), timeout=1)"]),
                    capture_output=True, timeout=30,
                )
                if probe.returncode == 0:
                    break
            except subprocess.TimeoutExpired:
                pass
            time.sleep(0.5)
        started.append(_ray(net, ["--address", address], temp / "worker"))
        end = time.monotonic() + 240
        while _alive_nodes(net, address) < 2:
            assert time.monotonic() < end, "the two Ray nodes did not come up"
            time.sleep(1)
        yield net, address, started[0], started[1]
    finally:
        for proc in reversed(started):
            _kill_tree(proc)
        net.close()
        shutil.rmtree(temp, ignore_errors=True)


def _sweep(net: Net, file: Path, out: Path, address: str) -> subprocess.Popen[str]:
    env = {**os.environ, "WISEMOVE_PROGRESS_EVERY": "1"}
    return subprocess.Popen(
        net.cmd([sys.executable, "-m", "wisemove.sweep", str(file), "--out", str(out), "--address", address,
                 "--checkpoint-every", "100"]),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=env,
    )


def _attempts(run_dir: Path) -> list[dict]:
    path = run_dir / "sweep-attempts.jsonl"
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_a_sweep_survives_a_killed_worker_node(cluster, tmp_path: Path) -> None:
    net, address, _head, worker = cluster
    file = tmp_path / "sweep.json"
    file.write_text(json.dumps(SWEEP))

    # the undisturbed run, spread over both nodes
    calm = _sweep(net, file, tmp_path / "calm", address)
    calm_out, err = calm.communicate(timeout=DEADLINE)
    assert calm.returncode == 0, err
    calm_doc = json.loads((tmp_path / "calm" / "table2.json").read_text())
    runs = json.loads((tmp_path / "calm" / "results.json").read_text())["runs"]
    assert len({r["node"] for r in runs}) == 2, "the runs did not land on both nodes"

    # the same sweep; the worker node dies while it trains a run past a checkpoint
    rough_out = tmp_path / "rough"
    rough = _sweep(net, file, rough_out, address)
    try:
        victim = None
        end = time.monotonic() + DEADLINE
        while victim is None:
            assert time.monotonic() < end and rough.poll() is None, "no run reached a checkpoint on the worker node"
            worker_pids = set(_descendants(worker.pid))
            for run_dir in sorted((rough_out / "table2" / "with").glob("*/trial-*")):
                tries = _attempts(run_dir)
                on_worker = tries and tries[-1]["pid"] in worker_pids
                if on_worker and (run_dir / "checkpoint" / "state.json").exists() and not (run_dir / "policy.safetensors").exists():
                    victim = run_dir
                    break
            time.sleep(0.05)
        _kill_tree(worker)
        out, err = rough.communicate(timeout=DEADLINE)
    finally:
        if rough.poll() is None:
            rough.kill()
            rough.wait()
    assert rough.returncode == 0, err
    assert len(_attempts(victim)) == 2, f"{victim} was not retried"
    rough_doc = json.loads((rough_out / "table2.json").read_text())
    assert rough_doc["with"] == calm_doc["with"] and rough_doc["without"] == calm_doc["without"]
    assert out.splitlines()[:-1] == calm_out.splitlines()[:-1]

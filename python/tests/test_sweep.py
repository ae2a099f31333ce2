"""Sweeps on a local Ray (`python -m wisemove.sweep`): a tiny Table 2 sweep gives
exactly the JSON and the table of `wisemove reproduce table2` with the same
settings; a re-run skips finished runs; another sweep into the same directory, a
malformed file, an unknown option or field and an unwritable --out are refused
with exit code 2 and nothing on stdout; a grid adds one entry per point."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, cli_binary

#: The tests that run sweeps need Ray (`wisemove[sweep]`; test.sh installs it).
needs_ray = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="wisemove[sweep] (ray) is not installed"
)

from wisemove import _wisemove  # noqa: E402
from wisemove import sweep as sweep_cli  # noqa: E402
from wisemove._sweep_plan import SweepError, load, override, parse, prepare_out  # noqa: E402

#: Run as `python -c LOOPBACK_EXEC CMD...`: brings the loopback interface up and
#: executes CMD. In a network namespace of its own (`unshare -n`) Ray then finds no
#: address but 127.0.0.1, so every connection of the test stays on loopback.
LOOPBACK_EXEC = """
import fcntl, os, socket, struct, sys
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
    flags = struct.unpack("16sH", fcntl.ioctl(s, 0x8913, struct.pack("16sH", b"lo", 0)))[1]
    fcntl.ioctl(s, 0x8914, struct.pack("16sH", b"lo", flags | 1))
os.execvp(sys.argv[1], sys.argv[1:])
"""


def _namespaces_work() -> bool:
    try:
        p = subprocess.run(
            ["unshare", "-n", sys.executable, "-c", LOOPBACK_EXEC, "true"],
            capture_output=True, timeout=30,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return p.returncode == 0


#: Whether this machine lets the tests make network namespaces (root, util-linux).
NAMESPACES = _namespaces_work()


def loopback(cmd: list[str]) -> list[str]:
    """`cmd` in a network namespace of its own with only loopback (when the machine
    allows one; else `cmd` as it is)."""
    if not NAMESPACES:
        return cmd
    return ["unshare", "-n", sys.executable, "-c", LOOPBACK_EXEC, *cmd]


TINY = {
    "seed": 3,
    "train": {"options": ["Stop", "Wait"], "trials": 2, "steps": 300},
    "evaluate": {"episodes": 5},
}


def _write(path: Path, doc: object) -> Path:
    path.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return path


def _sweep(args: list[str], timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "WISEMOVE_PROGRESS_EVERY": "1"}
    return subprocess.run(
        loopback([sys.executable, "-m", "wisemove.sweep", *args]),
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=env,
    )


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, subprocess.CompletedProcess[str]]:
    tmp = tmp_path_factory.mktemp("sweep")
    file = _write(tmp / "tiny.json", TINY)
    out = tmp / "out"
    p = _sweep([str(file), "--out", str(out), "--num-cpus", "2", "--checkpoint-every", "100"])
    assert p.returncode == 0, p.stderr
    return file, out, p


@needs_ray
def test_a_tiny_sweep_gives_the_table2_document_and_progress(tiny) -> None:
    file, out, p = tiny
    doc = json.loads((out / "table2.json").read_text())
    assert doc["table"] == 2
    assert list(doc["with"]) == ["Stop", "Wait"] and list(doc["without"]) == ["Stop", "Wait"]
    for row in ("with", "without"):
        for cell in doc[row].values():
            assert cell["trials"] == 2 and len(cell["values"]) == 2
            assert all(0.0 <= v <= 100.0 for v in cell["values"])
    assert (doc["steps"], doc["episodes"], doc["trials"], doc["seed"]) == (300, 5, 2, 3)
    assert (out / "table2.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # every run is one directory of `reproduce table2`'s layout, with its seed
    results = json.loads((out / "results.json").read_text())
    assert results["done"] == results["total"] == 8
    for r in results["runs"]:
        assert r["seed"] == _wisemove.table2_trial_seed(3, r["option"], r["additional_ltl"], r["trial"])
        assert r["attempts"] == 1 and r["cpu_seconds"] > 0
        assert (out / "table2" / r["name"] / "evaluation.json").is_file()
    assert "runs done" in p.stderr and "ETA" in p.stderr and "failed" in p.stderr
    assert p.stdout.startswith("Table 2 (verdict profile): % success")
    assert doc["profile"] == "verdict" and doc["evaluation_seed"] == 3
    # the runs trained under the profile the plan records
    assert json.loads((out / "sweep.json").read_text())["train"]["profile"] == "verdict"
    run = json.loads((out / "table2" / "with" / "Stop" / "trial-0" / "run.json").read_text())
    assert run["profile"] == "verdict"
    assert "(8 stages run, 0 already done)" in p.stdout


@needs_ray
def test_the_sweep_equals_wisemove_reproduce_table2(tiny, tmp_path: Path) -> None:
    binary = cli_binary()
    if binary is None:
        pytest.skip("the wisemove binary is not built (cargo build --release)")
    _, out, p = tiny
    ref = tmp_path / "reproduce"
    r = subprocess.run(
        [binary, "reproduce", "table2", "--trials", "2", "--steps", "300", "--episodes", "5",
         "--options", "Stop,Wait", "--seed", "3", "--jobs", "2", "--checkpoint-every", "100",
         "--out", str(ref)],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    mine = json.loads((out / "table2.json").read_text())
    theirs = json.loads((ref / "table2.json").read_text())
    for key in ("table", "with", "without", "steps", "episodes", "trials", "seed", "evaluation_seed", "profile"):
        assert mine[key] == theirs[key], key
    # the same printed table (the wall time aside), the verdict profile as the command's default
    assert p.stdout.splitlines()[:-1] == r.stdout.splitlines()[:-1]
    assert "(verdict profile)" in r.stdout.splitlines()[0]
    for name in ("with/Stop/trial-1", "without/Wait/trial-0"):
        a = json.loads((out / "table2" / name / "evaluation.json").read_text())
        b = json.loads((ref / "table2" / name / "evaluation.json").read_text())
        assert a == b
    # each option's own hyperparameters, as the command takes them (Stop's actor step)
    for name, lr in (("with/Stop/trial-0", 1e-3), ("without/Wait/trial-0", 1e-4)):
        a = json.loads((out / "table2" / name / "run.json").read_text())["config"]
        b = json.loads((ref / "table2" / name / "run.json").read_text())["config"]
        assert a == b and abs(a["actor_adam"]["lr"] - lr) < 1e-12, name


@needs_ray
def test_a_rerun_skips_finished_runs_and_another_sweep_is_refused(tiny, tmp_path: Path) -> None:
    file, out, _ = tiny
    before = json.loads((out / "table2.json").read_text())
    p = _sweep([str(file), "--out", str(out)])
    assert p.returncode == 0, p.stderr
    assert "(0 stages run, 8 already done)" in p.stdout
    after = json.loads((out / "table2.json").read_text())
    assert after["with"] == before["with"] and after["without"] == before["without"]
    other = _write(tmp_path / "other.json", {**TINY, "train": {**TINY["train"], "steps": 400}})
    p = _sweep([str(other), "--out", str(out)])
    assert p.returncode == 2 and p.stdout == ""
    assert "made by another sweep" in p.stderr and "train.steps is 300 there, 400 here" in p.stderr
    # the same sweep under the other profile is another plan too
    p = _sweep([str(file), "--out", str(out), "--profile", "shaped"])
    assert p.returncode == 2 and p.stdout == ""
    assert 'train.profile is "verdict" there, "shaped" here' in p.stderr, p.stderr


@needs_ray
def test_trials_and_profile_from_the_command_line(tmp_path: Path) -> None:
    # --trials over the file's (the paper's 100 works the same way; here 3 of 200
    # steps), --profile shaped over the default
    doc = {"seed": 2, "train": {"options": ["Stop"], "additional_ltl": True, "trials": 1, "steps": 200},
           "evaluate": {"episodes": 3}}
    file = _write(tmp_path / "few.json", doc)
    out = tmp_path / "out"
    p = _sweep([str(file), "--out", str(out), "--num-cpus", "2", "--trials", "3", "--profile", "shaped"])
    assert p.returncode == 0, p.stderr
    result = json.loads((out / "table2.json").read_text())
    assert result["trials"] == 3 and result["profile"] == "shaped"
    assert result["with"]["Stop"]["trials"] == 3 and result["without"] == {}
    plan = json.loads((out / "sweep.json").read_text())
    assert (plan["train"]["trials"], plan["train"]["profile"]) == (3, "shaped")
    for t in range(3):
        run = json.loads((out / "table2" / "with" / "Stop" / f"trial-{t}" / "run.json").read_text())
        assert run["profile"] == "shaped"
        assert run["seed"] == _wisemove.table2_trial_seed(2, "Stop", True, t)
    assert p.stdout.startswith("Table 2 (shaped profile): % success of the low-level policies, mean (std) over 3 trials")
    # the row trained without the additional LTL is not in the sweep: not printed
    assert not any(line.startswith("Without") for line in p.stdout.splitlines())
    # the plan folder holds 3 shaped trials: the file's own settings are another plan
    p = _sweep([str(file), "--out", str(out)])
    assert p.returncode == 2 and p.stdout == "" and "made by another sweep" in p.stderr
    code = sweep_cli.main([str(file), "--out", str(tmp_path / "o"), "--trials", "0"])
    assert code == 2


@needs_ray
@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ("{\"train\": ", "not JSON: line 1"),
        ({"train": {"options": ["Stp"]}}, "train.options[0]: unknown option \"Stp\""),
        ({"train": {"stpes": 3}}, "train.stpes: unknown field"),
        ({"evaluate": {"episodes": 0}}, "evaluate.episodes: must be an integer"),
        ({"train": {"ddpg": {"gama": 0.9}}}, "train.ddpg: ddpg: unknown field `gama`"),
        ({"train": {"ddpg": {"tau": 2.0}}}, "ddpg.tau"),
        ({"train": {"grid": {"actor_adam.rate": [0.1]}}}, "unknown DdpgConfig field 'actor_adam.rate'"),
        ({"train": {"grid": {"batch_size": [0]}}}, "batch_size"),
        ({"train": {"trials": 2, "seeds": [1, 2]}}, "give trials or seeds, not both"),
        ({"train": {"steps": True}}, "train.steps: must be an integer"),
    ],
)
def test_bad_sweep_files_are_refused_naming_what_and_where(tmp_path: Path, capsys, doc, needle) -> None:
    file = _write(tmp_path / "bad.json", doc)
    code = sweep_cli.main([str(file), "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert str(file) in captured.err and needle in captured.err, captured.err
    assert not (tmp_path / "out").exists()


@needs_ray
def test_bad_flags_and_unusable_out_are_refused(tmp_path: Path, capsys) -> None:
    file = _write(tmp_path / "tiny.json", TINY)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    cases = [
        ([str(file), "--out", str(blocker)], "not a directory"),
        ([str(file), "--out", str(blocker / "sub")], "cannot create it"),
        ([str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")], "cannot read it"),
        ([str(file)], "--out"),
        ([str(file), "--out", str(tmp_path / "o"), "--max-retries", "-1"], "--max-retries"),
        ([str(file), "--out", str(tmp_path / "o"), "--address", "127.0.0.1:1"], "no Ray head answers"),
    ]
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    cases.append(([str(file), "--out", str(tmp_path / "full")], "holds no sweep"))
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        cases.append(([str(file), "--out", str(ro / "out")], "cannot create it"))
    for argv, needle in cases:
        code = sweep_cli.main(argv)
        captured = capsys.readouterr()
        assert code == 2 and captured.out == "", argv
        assert needle in captured.err, (argv, captured.err)


@needs_ray
def test_an_unwritable_out_is_refused_in_a_subprocess(tmp_path: Path) -> None:
    file = _write(tmp_path / "tiny.json", TINY)
    p = _sweep([str(file), "--out", "/proc/wisemove-sweep"])
    assert p.returncode == 2 and p.stdout == ""
    assert "--out /proc/wisemove-sweep" in p.stderr


def test_the_shipped_sweep_files_parse() -> None:
    for path in sorted((ROOT / "configs" / "sweeps").glob("*.json")):
        s = load(str(path))
        assert s.runs("/tmp/x"), path
    table2 = load(str(ROOT / "configs" / "sweeps" / "table2.json"))
    assert (table2.trials, table2.steps, table2.episodes, len(table2.runs("d"))) == (10, 100_000, 100, 100)
    # the paper's 100 trials per cell: 1,000 runs, each with its place's seed
    paper = override(table2, trials=100)
    runs = paper.runs("d")
    assert len(runs) == 1000 and paper.profile == "verdict"
    assert len({r.seed for r in runs}) == 1000
    last = runs[-1]
    assert (last.option, last.additional_ltl, last.trial) == ("ChangeLane", True, 99)
    assert last.seed == _wisemove.table2_trial_seed(0, "ChangeLane", True, 99)
    assert paper.normalized()["train"]["trials"] == 100
    grid = load(str(ROOT / "configs" / "sweeps" / "grid.json"))
    assert len(grid.points) == 4 and {c["batch_size"] for c in grid.configs} == {64, 128}


@needs_ray
def test_a_grid_adds_one_entry_per_point_with_paired_seeds(tmp_path: Path) -> None:
    doc = {
        "seed": 1,
        "train": {
            "options": ["Stop"],
            "additional_ltl": True,
            "trials": 2,
            "steps": 300,
            "ddpg": {"learning_starts": 100},
            "grid": {"actor_adam.lr": [0.001, 0.0001]},
        },
        "evaluate": {"episodes": 5},
    }
    file = _write(tmp_path / "grid.json", doc)
    out = tmp_path / "out"
    p = _sweep([str(file), "--out", str(out), "--num-cpus", "2"])
    assert p.returncode == 0, p.stderr
    result = json.loads((out / "table2.json").read_text())
    assert [pt["point"] for pt in result["points"]] == [{"actor_adam.lr": 0.001}, {"actor_adam.lr": 0.0001}]
    assert [pt["ddpg"]["actor_adam"]["lr"] for pt in result["points"]] == [0.001, 0.0001]
    for pt in result["points"]:
        assert pt["without"] == {} and pt["with"]["Stop"]["trials"] == 2
        assert pt["ddpg"]["learning_starts"] == 100
    runs = json.loads((out / "results.json").read_text())["runs"]
    by_point = [[r["seed"] for r in runs if r["point"] == g] for g in (0, 1)]
    assert by_point[0] == by_point[1] and len(set(by_point[0])) == 2
    for g in (0, 1):
        run = json.loads((out / f"point-{g}" / "table2" / "with" / "Stop" / "trial-0" / "run.json").read_text())
        assert run["config"]["actor_adam"]["lr"] == doc["train"]["grid"]["actor_adam.lr"][g]
        assert (out / f"point-{g}" / "table2.png").is_file()
    lines = p.stdout.splitlines()
    assert any("actor_adam.lr=0.001 " in line for line in lines)
    assert any("actor_adam.lr=0.0001" in line for line in lines)


def test_without_ray_the_sweep_says_how_to_install_it(tmp_path: Path, capsys, monkeypatch) -> None:
    file = _write(tmp_path / "tiny.json", TINY)
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    code = sweep_cli.main([str(file), "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert "needs Ray" in captured.err and "wisemove[sweep]" in captured.err


def test_former_ddpg_setting_names_read_with_a_deprecation_warning():
    # Stable-Baselines3's names are the settings' names; the former ones still read
    with pytest.deprecated_call(match="`warmup_steps` is deprecated, read as `learning_starts`"):
        config = _wisemove.ddpg_config({"warmup_steps": 5}, "Stop")
    assert config["learning_starts"] == 5
    assert "warmup_steps" not in config
    with pytest.raises(ValueError, match="duplicate field"):
        _wisemove.ddpg_config({"warmup_steps": 5, "learning_starts": 6})


def test_a_profile_is_checked_and_recorded_and_a_folder_from_before_it_reads_shaped(tmp_path: Path) -> None:
    with pytest.raises(SweepError, match='f.json: train.profile: must be one of "verdict", "shaped", "generic", got the string "verdic"'):
        parse({"train": {"profile": "verdic"}}, "f.json")
    assert parse({"train": {"profile": "generic"}}, "f.json").profile == "generic"
    with pytest.raises(SweepError, match="--profile must be one of"):
        override(parse({}, "f.json"), profile="fast")
    with pytest.raises(SweepError, match="lists train.seeds"):
        override(parse({"train": {"seeds": [1, 2]}}, "f.json"), trials=5)
    verdict = parse(TINY, "tiny.json")
    shaped = parse({**TINY, "train": {**TINY["train"], "profile": "shaped"}}, "tiny.json")
    assert verdict.profile == "verdict" and verdict.normalized()["train"]["profile"] == "verdict"
    assert override(verdict, profile="shaped").normalized() == shaped.normalized()
    # a sweep.json written before the profile was recorded: those sweeps trained shaped
    out = tmp_path / "old"
    out.mkdir()
    old = shaped.normalized()
    del old["train"]["profile"]
    (out / "sweep.json").write_text(json.dumps(old))
    assert prepare_out(str(out), shaped) is True
    with pytest.raises(SweepError, match='train.profile is "shaped" there, "verdict" here'):
        prepare_out(str(out), verdict)


def test_the_table_text_and_document_are_the_rust_ones() -> None:
    # the native module makes the document and prints it as `reproduce table2` does
    doc = _wisemove.table2_document(
        [("Stop", [50.0, 100.0], [10.0, 0.0], [4.0, 2.0])], [("Stop", [0.0, 20.0], [0.0, 0.0], [None, 1.0])],
        300, 5, 2, 3, 7, "verdict", 1.25,
    )
    assert list(doc) == ["table", "with", "without", "steps", "episodes", "trials", "seed",
                         "evaluation_seed", "profile", "wall_seconds"]
    assert doc["with"]["Stop"]["mean"] == 75.0 and doc["with"]["Stop"]["additional_ltl_violation"] == 5.0
    # the waited shares' mean; a trial without failure classes leaves the cell without one
    assert doc["with"]["Stop"]["waited"] == 3.0 and "waited" not in doc["without"]["Stop"]
    text = _wisemove.table2_text(doc, 4, 0).splitlines()
    assert text[0].startswith("Table 2 (verdict profile): % success") and "(seeds 7 to 11)" in text[0]
    assert text[1].split() == ["Add'l", "LTL", "Stop"]
    assert text[2].split() == ["Without", "10.0", "(10.0)"]
    assert text[7].split() == ["With", "75.0", "(25.0)"]
    assert text[9].split()[-1] == "5.0"  # the violations' mean
    assert text[10].split()[-1] == "3.0"  # the waited shares' mean
    assert text[11].split()[-2:] == ["87.6", "(20.4)"]  # the paper's "with" Stop
    assert text[12].split()[:4] == ["With", "-", "without", "+65.0"]
    assert text[-1] == "wall time 1.2 s (4 stages run, 0 already done)"
    with pytest.raises(ValueError, match="Stp"):
        _wisemove.table2_document([("Stp", [1.0], [0.0], [None])], [], 1, 1, 1, 0, 0, "verdict", 0.0)
    with pytest.raises(ValueError, match="a Table 2 document"):
        _wisemove.table2_text({}, 0, 0)
    with pytest.raises(ValueError, match="expected a dict"):
        _wisemove.table2_text("{}", 0, 0)


def test_the_sweep_writes_json_through_the_native_atomic_writer(tmp_path: Path) -> None:
    from wisemove._sweep_plan import write_json

    path = tmp_path / "out.json"
    write_json(str(path), {"b": [1, 2.5], "a": "é"})
    assert path.read_text(encoding="utf-8") == json.dumps({"b": [1, 2.5], "a": "é"}, indent=2) + "\n"
    with pytest.raises(ValueError, match="not JSON"):
        _wisemove.write_json_atomic(str(path), '{"half": ')
    assert json.loads(path.read_text(encoding="utf-8"))["b"] == [1, 2.5]
    with pytest.raises(OSError, match="no-such-folder"):
        write_json(str(tmp_path / "no-such-folder" / "x.json"), {})
    assert sorted(os.listdir(tmp_path)) == ["out.json"]

"""CLI misuse gives exit code 2 and one line on stderr, and writes nothing: non-finite or
non-positive durations and rates, an output named like a .mcap file or an existing bag."""

from __future__ import annotations

import pytest

from track_twin import cli


def _run(argv, capsys) -> tuple[int, str]:
    try:
        code = cli.main(argv)
    except SystemExit as e:  # argparse
        code = e.code
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "0", "-1", "abc"])
def test_simulate_refuses_a_bad_duration(value, tmp_path, capsys):
    code, err = _run(["simulate", "--duration", value, "--out", str(tmp_path / "b")], capsys)
    assert code == 2 and err.count("\n") == 1 and "--duration" in err, err
    assert not (tmp_path / "b").exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-1"])
def test_up_refuses_a_bad_duration_or_rate(value, capsys):
    for opt in ("--duration", "--real-time-factor"):
        code, err = _run(["up", opt, value], capsys)
        assert code == 2 and err.count("\n") == 1 and opt in err, err


def test_simulate_refuses_a_file_name_and_an_existing_bag(tmp_path, capsys):
    code, err = _run(["simulate", "--duration", "0.01", "--out", str(tmp_path / "x.mcap"), "--quiet"], capsys)
    assert code == 2 and err.count("\n") == 1 and "x.mcap" in err, err
    bag = tmp_path / "bag"
    assert _run(["simulate", "--duration", "0.004", "--out", str(bag), "--quiet"], capsys)[0] == 0
    before = sorted((p.name, p.stat().st_size) for p in bag.iterdir())
    code, err = _run(["simulate", "--duration", "0.004", "--out", str(bag), "--quiet"], capsys)
    assert code == 2 and err.count("\n") == 1 and str(bag) in err, err
    assert sorted((p.name, p.stat().st_size) for p in bag.iterdir()) == before  # nothing lost


def test_replay_refuses_a_non_finite_rate(capsys):
    from track_twin import replay

    with pytest.raises(SystemExit) as e:
        replay.build_parser().parse_args(["some_bag", "--rate", "nan"])
    assert e.value.code == 2 and capsys.readouterr().err.count("\n") == 1


def test_launcher_skips_a_polled_message_without_a_step_or_of_another_run():
    """A foreign 8-byte message on a polled stream is counted, so is a message of another run (a
    later step), and the newest readable step of this run is kept."""
    from types import SimpleNamespace

    from track_msgs.msg import BodyStates

    from track_twin.flat_cdr import encode, plan_of
    from track_twin.launch import Launcher

    def msg(step, run):
        return encode(plan_of(BodyStates), 10**9, "ground",
                      {"step": step, "run_id": run, **{n: [] for n, s, _, _ in plan_of(BodyStates) if s}})

    queue = [msg(4280, 7), bytes.fromhex("0001000000ffffff"), msg(9999, 8)]

    class Handle:
        def take_message(self, _type, _raw):
            return (queue.pop(0), None) if queue else None

    me = SimpleNamespace(_steps=[(SimpleNamespace(handle=Handle(), msg_type=BodyStates), "last_state_step")],
                         undecodable=0, foreign=0, run_id=7, last_state_step=-1)
    Launcher._poll_steps(me)
    assert (me.last_state_step, me.undecodable, me.foreign) == (4280, 1, 1)


@pytest.mark.slow
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT"])
def test_sigterm_to_simulate_finalises_its_bag(tmp_path, signame):
    """The signal ends the run after the sample being written (never inside a bag write: an
    exception raised from the handler once left a closed but inconsistent bag), exit 130."""
    import signal
    import subprocess
    import sys
    import time

    from track_twin.bag import BagReader

    bag = tmp_path / "bag"
    p = subprocess.Popen([sys.executable, "-m", "track_twin.cli", "simulate", "--duration", "60", "--out", str(bag),
                          "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120
    while not list(bag.glob("*.mcap")) and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.2)
    time.sleep(2.0)  # some samples written
    p.send_signal(getattr(signal, signame))
    out = p.communicate(timeout=60)[0]
    assert p.returncode == 130 and "Traceback" not in out and f"interrupted ({signame})" in out, out
    r = BagReader(bag)
    assert r.finalised and (bag / "metadata.yaml").is_file() and "/track/body_states" in r.topics, \
        (r.problems, out)


def test_up_refuses_an_existing_bag_or_a_file_as_its_record_folder(tmp_path, capsys):
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("old run")
    (tmp_path / "f").write_text("x")
    for target, why in ((bag, "not empty"), (tmp_path / "f", "not a directory")):
        code, err = _run(["up", "--duration", "1", "--record", str(target)], capsys)
        assert code == 2 and err.count("\n") == 1 and why in err and str(target) in err, err
    assert (bag / "metadata.yaml").read_text() == "old run"  # nothing lost

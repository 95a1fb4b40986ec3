"""The launcher's start-up decisions without DDS (:class:`track_twin.startup.StartupWatch`); the
same over DDS: test_reliability_launcher.py, test_suite_dds.py."""

from __future__ import annotations

from track_twin.startup import StartupWatch, recorder_matched, recorder_matched_line

WHERE = "namespace /, ROS_DOMAIN_ID 7"


def test_of_two_claims_exactly_one_launcher_refuses_the_later():
    a, b = StartupWatch(11, started=100.0), StartupWatch(22, started=101.5)
    a.on_status("track_twin_launcher: run", "starting", b.claim(), sim_started=False)
    b.on_status("track_twin_launcher: run", "starting", a.claim(), sim_started=False)
    assert a.refusal(WHERE) == ""
    line = b.refusal(WHERE)
    assert line.startswith(f"another twin is running in {WHERE} (its launcher, run 11, started 1.5 s before") and \
        "\n" not in line
    # the same start: the lower run id (as text, alike on both sides) wins
    c, d = StartupWatch(5, started=100.0), StartupWatch(6, started=100.0)
    c.on_status("track_twin_launcher: run", "", d.claim(), False)
    d.on_status("track_twin_launcher: run", "", c.claim(), False)
    assert [bool(c.refusal(WHERE)), bool(d.refusal(WHERE))] == [False, True]
    # its own claim (it hears its own status) is no peer; garbled ones are ignored, never raise
    a.on_status("track_twin_launcher: run", "", a.claim(), False)
    for garbled in ({"started": "1.0"}, {"run_id": "x", "started": "1.0"}, {"run_id": "3", "started": "nan"},
                    {"run_id": "3", "started": "soon"}):
        a.on_status("track_twin_launcher: run", "", garbled, False)
    assert set(a.peers) == {"22"} and a.refusal(WHERE) == ""


def test_a_simulation_heard_before_ours_started_refuses_after_it_is_ours():
    w = StartupWatch(1)
    w.on_status("track_sim_node: simulation", "running", {"sim_time": "3.2"}, sim_started=False)
    assert "its simulation reports 'track_sim_node: simulation' at sim time 3.2 s" in w.refusal(WHERE)
    mine = StartupWatch(2)
    mine.on_status("track_sim_node: simulation", "paused", {"sim_time": "0.0"}, sim_started=True)
    mine.on_status("track_sim_node: pace", "keeping pace", {"sim_time": "1.5", "achieved_rtf": "1.0"}, True)
    assert mine.refusal(WHERE) == "" and mine.sim_heard and mine.sim_time == 1.5
    assert mine.sim_status == "keeping pace sim_time=1.5 achieved_rtf=1.0"


def test_unmatched_names_every_consumer_that_has_not_matched_the_simulation():
    w = StartupWatch(1)
    recorded = {"/ns/track/body_states": "track_sim_node", "/ns/track/link_stress": "track_stress_node"}
    assert w.unmatched([], [], recorded) == [
        "the stress node's /track/link_loads", "the launcher's /track/body_states",
        "the recorder's /ns/track/body_states", "the recorder's /ns/track/link_stress"]
    w.on_status("track_stress_node: subscriber", "", {"matched_from": "stranger,track_sim_node"}, True)
    lines = ["[record] track-record: matched /ns/track/body_states from stranger",  # not ours yet
             "[record] track-record: matched /ns/track/link_stress from track_stress_node"]
    assert w.unmatched(["track_sim_node"], lines, recorded) == ["the recorder's /ns/track/body_states"]
    lines.append("[record] track-record: matched /ns/track/body_states from stranger, track_sim_node")
    assert w.unmatched(["track_sim_node"], lines, recorded) == []
    assert w.unmatched(["track_sim_node"], None, recorded) == []  # no recorder


def test_the_simulations_own_last_step_and_end_are_kept_for_the_drain():
    w = StartupWatch(1)
    w.on_status("track_sim_node: pace", "keeping pace", {"last_step": "None"}, True)
    assert w.sim_last_step == -1 and not w.sim_finished
    w.on_status("track_sim_node: pace", "keeping pace", {"last_step": "24360"}, True)
    w.on_status("track_sim_node: simulation", "finished", {"last_step": "25000"}, True)
    assert w.sim_last_step == 25000 and w.sim_finished
    d = StartupWatch(2)
    d.on_status("track_sim_node: simulation", "diverged: step 20", {}, True)
    assert d.sim_finished and d.sim_last_step == -1


def test_the_recorders_matched_line_reads_back_as_written():
    line = recorder_matched_line("/ns/track/link_stress", ["track_stress_node", "stranger"])
    assert recorder_matched([line]) == {"/ns/track/link_stress": ["track_stress_node", "stranger"]}
    assert recorder_matched([f"[record] track-record: {line}"]) == recorder_matched([line])
    assert recorder_matched(["track-record: recording /x (a/msg/B, reliable, volatile)", "unmatched /x from y"]) == {}

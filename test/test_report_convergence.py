"""The report's convergence section (issue 13, point 8) from a stored bench_convergence study."""

from __future__ import annotations

import hashlib
import json
from types import SimpleNamespace

from track_twin.report.convergence import STUDY, convergence_section


def _row(dt, d_mpa, peak_mpa=(80.0, 13.7)):
    return {"dt": dt, "names": ["rail_top_mid", "plate_overhang_root"],
            "modes": {"20": {"D_Pa": [x * 1e6 for x in d_mpa], "peak_Pa": [x * 1e6 for x in peak_mpa],
                             "f_max_hz": 4067.0}}}


def _ctx(dt=4e-4, law="linear", sha=("v", "l")):
    veh = SimpleNamespace(cfg=SimpleNamespace(contact=SimpleNamespace(law=law)))
    return SimpleNamespace(cfg=SimpleNamespace(veh=veh, step_dt=dt, link=SimpleNamespace(n_modes=20),
                                               vehicle_sha256=sha[0], link_sha256=sha[1]))


def test_section_says_what_is_not_converged_and_whose_config_it_is(tmp_path):
    study = tmp_path / "convergence.json"
    study.write_text(json.dumps({"config_sha256": {"vehicle.yaml": "v", "link_fe.yaml": "l"}, "command": "bench x",
                                 "machine": "2 cores", "date": "2026-12-17",
                                 "linear": [_row(4e-4, (0.08, 1.0)), _row(1e-4, (0.45, 1.6))]}))
    text = "\n".join(convergence_section(_ctx(), study))
    assert "| 4.0e-04 | 20 (4067) | 0.080 | 1.000 | 80.00 | 13.70 |" in text
    assert "from the same config files as this report" in text
    assert "**not converged** (up to 82 % off the finest)" in text and "+0.00 %" in text
    assert "`linear` none coarser than the finest (dt 1.0e-04 s, 20 modes)" in text
    assert "other config files" in "\n".join(convergence_section(_ctx(sha=("x", "l")), study))
    assert "not in the study" in "\n".join(convergence_section(_ctx(dt=3e-4), study))
    converged = json.loads(study.read_text())
    converged["linear"][0] = _row(4e-4, (0.44, 1.58))
    study.write_text(json.dumps(converged))
    text = "\n".join(convergence_section(_ctx(), study))
    assert "converged to 5 %" in text and "`linear` dt 4.0e-04 s with 20 modes" in text
    assert "Load sampling" not in text
    converged["linear"][1]["modes"]["20"]["sampled_D_Pa"] = {"4": [0.4e6, 1.6e6]}
    converged["linear"][1]["modes"]["20"]["evented_D_Pa"] = {"4": [0.45e6, 1.6e6]}
    study.write_text(json.dumps(converged))
    text = "\n".join(convergence_section(_ctx(), study))
    assert "| 1.0e-04 | 20 | 4.0e-04 | 0.400 (-11 %) | 1.600 (+0 %) |\n" \
           "| 1.0e-04 | 20 | 4.0e-04 + both steps of each contact change | 0.450 (+0 %) | 1.600 (+0 %) |" in text
    assert "is missing" in "\n".join(convergence_section(_ctx(), tmp_path / "none.json"))
    study.write_text("{")
    assert "cannot be read" in "\n".join(convergence_section(_ctx(), study))


def test_the_shipped_study_describes_the_shipped_config():
    """Change config/vehicle.yaml or link_fe.yaml and re-run bench/bench_convergence.py --json
    docs/convergence.json: the report must not pass off another config's convergence as this one's."""
    from track_core.paths import default_config

    s = json.loads(STUDY.read_text())
    for name in ("vehicle.yaml", "link_fe.yaml"):
        assert s["config_sha256"][name] == hashlib.sha256(default_config(name).read_bytes()).hexdigest(), name
    assert {"linear", "hunt_crossley"} <= set(s) and min(r["dt"] for r in s["linear"]) <= 1e-4


def test_sub_stepped_rows_are_labelled_and_matched_to_the_report_setting(tmp_path):
    """Rows run with contact-event sub-stepping are told apart from plain rows of the same dt: the
    table names them, the verdict uses the row of the report's own sub-stepping, the finest is a
    uniform dt, and a sub-stepped coarse dt within 10 % is named the coarsest converged setting."""
    study = tmp_path / "convergence.json"
    ev = {**_row(4e-4, (0.43, 1.52)), "substeps": 8, "kink_N": 500.0, "onset_N": 100.0}
    study.write_text(json.dumps({"config_sha256": {}, "linear": [
        _row(4e-4, (0.08, 1.0)), ev, _row(1e-4, (0.45, 1.6))]}))

    def ctx(k, onset=100.0):
        c = _ctx()
        c.cfg.veh.cfg.simulation = SimpleNamespace(event_substeps=k, event_kink=500.0, event_onset_force=onset)
        return c

    text = "\n".join(convergence_section(ctx(8), study))
    assert "| 4.0e-04 + 8 sub-steps at events (500 N kink, 100 N onset) | 20 (4067) | 0.430 | 1.520 |" in text
    assert "| 4.0e-04 | 20 (4067) | 0.080 | 1.000 |" in text
    assert "(dt 4.0e-04 s + 8 sub-steps at events (500 N kink, 100 N onset), 20 modes) against the finest" in text
    assert "converged to 10 % (5 % off the finest at worst)" in text
    assert "`linear` dt 4.0e-04 s + 8 sub-steps at events (500 N kink, 100 N onset) with 20 modes" in text
    plain = "\n".join(convergence_section(ctx(1), study))
    assert "(dt 4.0e-04 s, 20 modes) against the finest" in plain and "**not converged** (up to 82 %" in plain
    assert "is not in the study" in "\n".join(convergence_section(ctx(16), study))
    assert "is not in the study" in "\n".join(convergence_section(ctx(8, onset=0.0), study))   # another criterion

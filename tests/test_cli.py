"""``cas-plugin identify`` / ``distinguish`` as a user runs them: a subprocess, JSON, exit codes.

Exit codes: 0 for any verdict, 2 for bad input (message on stderr, nothing on
stdout), 3 for a computation failure.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

IDENTIFY_KEYS = {"model", "verdict", "solutions", "real_solutions", "dimension", "parameters",
                 "quantities", "free_parameters", "symmetries", "order", "nu", "bounds", "mode",
                 "seed", "backend"}
DISTINGUISH_KEYS = {"verdict", "directions", "order", "nu", "nu_certificate", "certificate",
                    "witness", "bounds", "mode", "seed", "backend"}
# wall-clock time is the one field that legitimately changes between identical runs
TIMING_KEYS = {"seconds"}


@pytest.fixture(scope="module")
def identify_A(cli, paper_paths):
    return cli("identify", paper_paths["A"], "--json")


@pytest.fixture(scope="module")
def distinguish_AB(cli, paper_paths):
    return cli("distinguish", paper_paths["A"], paper_paths["B"], "--json")


def _without_timing(data):
    if isinstance(data, dict):
        return {k: _without_timing(v) for k, v in data.items() if k not in TIMING_KEYS}
    if isinstance(data, list):
        return [_without_timing(v) for v in data]
    return data


def test_identify_json(identify_A):
    assert identify_A.returncode == 0, identify_A.stderr
    d = identify_A.json()
    assert IDENTIFY_KEYS <= set(d)
    assert d["model"] == "paper-A" and d["verdict"] == "globally_identifiable"
    assert d["solutions"] == 1 and d["real_solutions"] == 1 and d["dimension"] == 0
    assert set(d["parameters"]) == {"p1", "p2", "p3", "p4", "p5"}
    assert set(d["quantities"]) == {"edge_normal", "vertex_in_gripper", "edge_offset"}
    assert d["free_parameters"] == [] and d["symmetries"] == []
    from cas_plugin.algebra.backends import resolve_backend_name

    assert d["mode"] == "generic" and d["seed"] == 0
    assert d["backend"] == resolve_backend_name("auto")  # modular where Singular is
    assert {"beta", "nu_min", "nu_star_max", "nu_max", "k_min", "k_max"} <= set(d["bounds"])


def test_identify_json_for_an_unidentifiable_model(cli, paper_paths):
    r = cli("identify", paper_paths["C"], "--json")
    assert r.returncode == 0, r.stderr
    d = r.json()
    assert IDENTIFY_KEYS <= set(d)
    assert d["verdict"] == "unidentifiable" and d["solutions"] is None
    assert d["real_solutions"] is None and d["dimension"] == 1
    assert len(d["free_parameters"]) == 1
    assert d["quantities"]["face_normal"]["verdict"] == "globally_identifiable"


def test_distinguish_json(distinguish_AB):
    assert distinguish_AB.returncode == 0, distinguish_AB.stderr
    d = distinguish_AB.json()
    assert DISTINGUISH_KEYS <= set(d)
    assert set(d["directions"]) == {"a_to_b", "b_to_a"}
    assert d["verdict"] == "distinguishable" and d["order"] == 2 and d["nu"] == 8
    assert d["nu_certificate"] == 3 and d["witness"] is None
    assert set(d["certificate"]["a_to_b"]["generic"]) == {"a3=b3", "a5=b5"}
    assert set(d["certificate"]["a_to_b"]["uniform"]) == {"a5=b5", "a6=b6", "H_b1"}


def test_distinguish_json_with_given_and_witness(cli, paper_paths):
    plain = cli("distinguish", paper_paths["Cprime"], paper_paths["D"], "--json")
    given = cli("distinguish", paper_paths["Cprime"], paper_paths["D"], "--given", "p3=q3,p4=q4",
                "--json")
    assert plain.returncode == 0 and given.returncode == 0, plain.stderr + given.stderr
    w = plain.json()
    assert w["verdict"] == "indistinguishable"
    assert w["witness"] == {"q1": "p1", "q2": "p2", "q3": "p4", "q4": "-p3", "q7": "p7",
                            "q8": "p8", "q9": "p9", "q10": "p10"}
    g = given.json()
    assert DISTINGUISH_KEYS <= set(g)
    assert g["verdict"] == "distinguishable" and g["order"] == 1


def test_given_from_the_eq_28_condition_file(cli, paper_paths, paper_dir):
    r = cli("distinguish", paper_paths["Cprime"], paper_paths["D"], "--given",
            paper_dir / "ex4-known-angle.yaml", "--json")
    assert r.returncode == 0, r.stderr
    d = r.json()
    assert d["verdict"] == "distinguishable" and d["given"] == {"p3": "q3", "p4": "q4"}


def test_backend_option(cli, paper_paths, identify_A):
    r = cli("identify", paper_paths["A"], "--backend", "sympy", "--json")
    assert r.returncode == 0, r.stderr
    d = r.json()
    assert d["backend"] == "sympy" and d["verdict"] == identify_A.json()["verdict"]
    assert d["nu"] == identify_A.json()["nu"]


def test_text_output_is_not_json(cli, paper_paths):
    r = cli("identify", paper_paths["A"])
    assert r.returncode == 0
    assert r.stdout.startswith("paper-A: globally_identifiable")
    with pytest.raises(json.JSONDecodeError):
        json.loads(r.stdout)


def test_seed_is_recorded_and_the_verdict_kept(cli, paper_paths, identify_A):
    r = cli("identify", paper_paths["A"], "--seed", "7", "--json")
    assert r.returncode == 0
    d = r.json()
    assert d["seed"] == 7 and d["verdict"] == identify_A.json()["verdict"]
    assert d["point"] != identify_A.json()["point"]


def test_json_is_byte_stable(cli, paper_paths, identify_A):
    again = cli("identify", paper_paths["A"], "--json")
    assert again.stdout == identify_A.stdout


def test_json_is_stable_apart_from_timing(cli, paper_paths, identify_A, distinguish_AB):
    again = cli("identify", paper_paths["A"], "--json")
    assert _without_timing(again.json()) == _without_timing(identify_A.json())
    # keys sorted, so the text is canonical too
    assert list(identify_A.json()) == sorted(identify_A.json())
    again = cli("distinguish", paper_paths["A"], paper_paths["B"], "--json")
    assert _without_timing(again.json()) == _without_timing(distinguish_AB.json())


# ---------------------------------------------------------------- bad input: exit 2

def _assert_bad_input(r, *fragments):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert r.stdout == ""
    for fragment in fragments:
        assert fragment in r.stderr, r.stderr


def test_malformed_model_exits_2(cli, data_dir):
    path = data_dir / "malformed" / "unknown_symbol.yaml"
    r = cli("identify", path, "--json")
    _assert_bad_input(r, "cas-plugin: error:", str(path), "field equations[0]",
                      "unknown symbol 'q'")


def test_code_injection_exits_2_and_runs_nothing(cli, tmp_path):
    sentinel = tmp_path / "pwned"
    path = tmp_path / "evil.yaml"
    path.write_text("name: evil\nsensors: [x]\nparameters: [p]\nequations:\n"
                    f"  - \"p*x - __import__('os').system('touch {sentinel}')\"\n",
                    encoding="utf-8")
    r = cli("identify", path, "--json")
    _assert_bad_input(r, str(path), "is not allowed")
    assert not sentinel.exists()


def test_missing_file_exits_2(cli, tmp_path):
    r = cli("identify", tmp_path / "absent.yaml")
    _assert_bad_input(r, "cannot read model file", "absent.yaml")


def test_bad_order_exits_2(cli, paper_paths):
    _assert_bad_input(cli("identify", paper_paths["A"], "--order", "-1"), "--order", "-1")
    _assert_bad_input(cli("distinguish", paper_paths["A"], paper_paths["B"], "--max-order", "99"),
                      "--max-order", "99")


def test_bad_given_exits_2(cli, paper_paths):
    r = cli("distinguish", paper_paths["Cprime"], paper_paths["D"], "--given", "p3=z9")
    _assert_bad_input(r, "'z9' is not a parameter of paper-D")
    r = cli("distinguish", paper_paths["Cprime"], paper_paths["D"], "--given", "p3")
    _assert_bad_input(r, "A_PARAM=B_PARAM")


def test_usage_errors_exit_2(cli):
    _assert_bad_input(cli(), "usage")
    _assert_bad_input(cli("identify"), "usage")
    _assert_bad_input(cli("frobnicate"), "invalid choice")


def test_second_model_malformed_exits_2(cli, paper_paths, data_dir):
    path = data_dir / "malformed" / "exp.yaml"
    r = cli("distinguish", paper_paths["A"], path, "--json")
    _assert_bad_input(r, str(path), "function exp is not allowed")


# ---------------------------------------------------------------- computation failure: exit 3

def test_unsampleable_constraint_exits_3(cli, tmp_path):
    # p1**2 + p2**3 = 2 is neither a circle nor linear in a variable: no rational point is drawn
    path = tmp_path / "cubic-constraint.yaml"
    path.write_text("name: cubic-constraint\nsensors: [x, y]\nparameters: [p1, p2]\n"
                    "equations: [\"p1*x + p2 - y\"]\nconstraints: [\"p1**2 + p2**3 - 2\"]\n",
                    encoding="utf-8")
    r = cli("identify", path, "--json")
    assert r.returncode == 3, (r.returncode, r.stderr)
    assert r.stdout == ""
    assert "cas-plugin: computation failed:" in r.stderr and "cannot sample" in r.stderr


def _actions(parser, prefix=()):
    """(command words, argparse action) for every argument of every sub-command."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, (*prefix, name))
        elif not isinstance(action, argparse._HelpAction):
            yield prefix, action


def test_every_option_and_argument_has_help():
    from cas_plugin.cli import build_parser

    bare = [" ".join(words) + " " + (a.option_strings[0] if a.option_strings else a.dest)
            for words, a in _actions(build_parser()) if not a.help]
    assert not bare, f"without help: {bare}"


def test_a_closed_pipe_ends_quietly(repo_root):
    """``cas-plugin paper --json | head -c 20``: no traceback when the reader stops early.

    The JSON (about 100 kB) is larger than a pipe's buffer (64 kB), so the write does fail.
    """
    run = subprocess.run(f"'{sys.executable}' -m cas_plugin.cli paper --json | head -c 20",
                         shell=True, capture_output=True, text=True, cwd=repo_root)
    assert run.stdout.startswith("{") and "Traceback" not in run.stderr, run.stderr


def test_doctor_lists_the_backends_and_checks_the_modular_path(cli):
    import shutil

    result = cli("doctor", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["backends"][:2] == ["flint", "sympy"]
    if shutil.which("Singular"):
        assert info["auto"] == "modular" and "modular" in info["backends"]
        assert info["modular_check"]["ok"] is True
        assert all(2**29 < p < 2**30 for p in info["modular_check"]["primes"])
    else:
        assert info["auto"] == "flint" and "apt-get" in info["install_singular"]
    text = cli("doctor").stdout
    assert "auto means:" in text and "msolve:" in text

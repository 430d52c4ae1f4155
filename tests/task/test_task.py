"""Task contact graphs (issue 5): task files, composition, analysis, remedies, export, CLI.

Known answers:

* paper Example 1: the vertex-edge (A) and edge-vertex (B) states of the planar
  peg-in-hole are distinguishable;
* paper Example 4: the vertex on either of two orthogonal faces (C', D, Fig. 3) is
  indistinguishable with the witness of eq. (27), and distinguishable once the
  angle theta is known, which enters as ``p3 = q3, p4 = q4`` (eq. 28);
* paper Example 3: the vertex-face model C with three environment angles is
  unidentifiable with one free parameter; fixing its angle pair (p5, p6) at (1, 0)
  gives exactly model C' (eq. 23);
* hand derivation: model A with theta held fixed (sensors x, y only) has the
  coefficients a_x = p2, a_y = -p1 and a_0 = p5 + (p2 p3 - p1 p4) c - (p1 p3 + p2 p4) s
  + ...: p3, p4, p5 enter through one linear combination, a 2-dimensional solution set.

Every verdict comes from a theorem base in a temporary folder (the shipped base, when
present, is read first), so the tests never write the user's data folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import networkx as nx
import pytest
import sympy
import yaml

from cas_plugin.errors import ModelError
from cas_plugin.model.contact_model import model_from_mapping
from cas_plugin.task import (Feasibility, ModelRegistry, PairScope, RemedyKind, TaskAnalysis, VerdictSource,
                             analyse_task, apply_remedy, catalogue_variants, compose_task, export_text,
                             load_task, open_base, task_from_mapping, write_export)

REPO = Path(__file__).resolve().parents[2]
TASKS = REPO / "library" / "tasks"
SHIPPED = sorted(TASKS.glob("*.yaml"))
# the two-contact pair (two-point | line) of the planar task runs for minutes in the engine's
# uniform strength: the planar task is analysed under a budget, which records it inconclusive
PLANAR_BUDGET = 10.0


@pytest.fixture(scope="session")
def base_path(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("task-base") / "user.sqlite"


@pytest.fixture(scope="session")
def source(base_path):
    """Verdicts computed in this process (no budget), stored in the temporary user base."""
    return VerdictSource(open_base(base_path), budget=None)


@pytest.fixture(scope="session")
def budget_source(base_path):
    return VerdictSource(open_base(base_path), budget=PLANAR_BUDGET)


def _budgeted(path) -> bool:
    """The planar task, the spatial peg and the force-torque tasks: analysed under the budget
    (the shipped base holds their rows, some inconclusive at a larger budget)."""
    name = Path(path).stem
    return "planar" in name or "peg" in name or name.endswith("-ft")


def _source_for(path, source, budget_source):
    return budget_source if _budgeted(path) else source


@pytest.fixture(scope="session")
def fig3():
    return load_task(TASKS / "fig3-vertex-two-faces.yaml")


@pytest.fixture(scope="session")
def fig3_result(fig3, source):
    return analyse_task(fig3, source=source)


@pytest.fixture(scope="session")
def planar():
    return load_task(TASKS / "planar-peg-in-hole.yaml")


@pytest.fixture(scope="session")
def ex1_result(source):
    """Paper Example 1 as a two-state task (computes A, B and their pair in this process)."""
    task = _task([{"name": "vertex-edge", "contacts": [{"model": "paper-A"}]},
                  {"name": "edge-vertex", "contacts": [{"model": "paper-B"}]}])
    return analyse_task(task, source=source)


@pytest.fixture(scope="session")
def planar_result(planar, source, budget_source, ex1_result):
    # the states and the transition pairs first, in this process (no worker start-up); the
    # all-pairs analysis then only meets the slow pair in a budgeted worker
    analyse_task(planar, pairs="adjacent", source=source, remedies=False)
    return analyse_task(planar, source=budget_source)


@pytest.fixture(scope="session")
def shipped_results(source, budget_source, fig3_result, planar_result):
    """Every shipped task analysed once (cold for this base), by file name."""
    out = {}
    for path in SHIPPED:
        task = load_task(path)
        out[path.name] = analyse_task(task, source=_source_for(path, source, budget_source))
    return out


def _task(states, **extra):
    return task_from_mapping({"name": "t", "dimension": extra.pop("dimension", 2),
                              "states": states, **extra}, path="t.yaml")


# -- task files: validation -----------------------------------------------------------------

def _write(tmp_path, data, name="task.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


GOOD = {"name": "t", "dimension": 2, "states": [
    {"name": "a", "contacts": [{"model": "paper-A"}]},
    {"name": "b", "contacts": [{"model": "paper-B"}]}], "transitions": [["a", "b"]]}


def _with(**changes):
    data = json.loads(json.dumps(GOOD))
    for path, value in changes.items():
        node, keys = data, path.split("__")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if value is _DELETE:
            del node[int(last) if last.isdigit() else last]
        else:
            node[int(last) if last.isdigit() else last] = value
    return data


_DELETE = object()


@pytest.mark.parametrize("changes, field, value, words", [
    ({"states__0__contacts__0__model": "paper-AA"}, "states[0].contacts[0].model", "paper-AA",
     "unknown model"),
    ({"states__1__contacts": []}, "states[1].contacts", "b", "state with no contacts"),
    ({"transitions": [["a", "c"]]}, "transitions[0]", "c", "unknown state"),
    ({"states__1__contacts__0__model": "paper-D"}, "states[1].contacts[0].model", "paper-D",
     "mixing 2D and 3D"),
    ({"dimension": 4}, "dimension", 4, "dimension must be 2"),
    ({"states__1__name": "a"}, "states[1].name", "a", "duplicate state name"),
    ({"colour": "red"}, "colour", None, "unknown field"),
    ({"known": ["p3"]}, "known[0]", "p3", "not a task parameter"),
    ({"states__0__contacts__0__shared": {"q3": "v"}}, "states[0].contacts[0].shared", "q3",
     "not a parameter of model paper-A"),
    ({"states__0__contacts__0__fixed": {"p5": "x"}}, "states[0].contacts[0].fixed.p5", "x",
     "integer or a fraction"),
    ({"sensors": ["x", "z"]}, "sensors[1]", "z", "not a sensor"),
    ({"transitions": [["a", "a"]]}, "transitions[0]", "a", "two different states"),
    ({"transitions": [["a", "b"], ["a", "b"]]}, "transitions[1]", ["a", "b"],
     "duplicate transition"),
    ({"states__0__contacts__0__known": ["p1"], "states__0__contacts__0__shared": {"p1": "w"}},
     "states[0].contacts[0].known[0]", "p1", "made known for the whole task"),
])
def test_validation_errors_name_file_field_and_value(tmp_path, changes, field, value, words):
    path = _write(tmp_path, _with(**changes))
    with pytest.raises(ModelError) as err:
        load_task(path)
    exc = err.value
    assert exc.path == str(path) and exc.field == field and exc.value == value, str(exc)
    assert words in str(exc) and str(path) in str(exc)


def test_unknown_model_suggests_close_names(tmp_path):
    with pytest.raises(ModelError, match="did you mean paper-A"):
        load_task(_write(tmp_path, _with(states__0__contacts__0__model="paper-AA")))


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ModelError, match="cannot read task file"):
        load_task(tmp_path / "missing.yaml")
    with pytest.raises(ModelError, match="invalid YAML at line"):
        load_task(_write(tmp_path, "name: [unclosed\n"))
    with pytest.raises(ModelError, match="missing required field"):
        load_task(_write(tmp_path, {"name": "t", "dimension": 2}))


def test_task_models_folder_is_searched_first(tmp_path):
    models = tmp_path / "my_models"
    models.mkdir()
    (models / "line.yaml").write_text(yaml.safe_dump({
        "name": "my-line", "sensors": ["theta", "x", "y"], "angles": ["theta"],
        "parameters": ["d"], "equations": ["x - d"]}))
    (models / "notes.yaml").write_text("just: a note\n")  # not a model: skipped
    path = _write(tmp_path, {"name": "t", "dimension": 2, "models": ["my_models"],
                             "states": [{"name": "a", "contacts": [{"model": "my-line"}]}]})
    task = load_task(path)
    assert task.registry.path("my-line") == models / "line.yaml"
    assert "paper-A" in task.registry  # the library is still searched
    with pytest.raises(ModelError, match="no such model file or folder"):
        load_task(_write(tmp_path, {"name": "t", "dimension": 2, "models": ["nowhere"],
                                    "states": [{"name": "a", "contacts": ["paper-A"]}]}))


def test_fixed_values_must_satisfy_the_constraints():
    task = _task([{"name": "a", "contacts": [{"model": "paper-A", "fixed": {"p1": 1, "p2": 1}}]}])
    with pytest.raises(ModelError, match="violate a constraint"):
        compose_task(task)


def test_shipped_tasks_load_and_their_models_round_trip():
    """Composed models must survive dump + model_from_mapping (the theorem-base workers do it)."""
    assert {p.stem for p in SHIPPED} >= {"planar-peg-in-hole", "fig3-vertex-two-faces",
                                         "cube-in-corner"}
    for path in SHIPPED:
        for cs in compose_task(load_task(path)):
            for m in (cs.model, cs.ident_model):
                again = model_from_mapping(m.to_mapping())
                assert again == m, (path.name, cs.name)


# -- composition --------------------------------------------------------------------------

def test_line_contact_shares_the_wall(planar):
    line = {cs.name: cs for cs in compose_task(planar)}["line"].model
    assert len(line.equations) == 2
    # the wall (cos, sin, offset) is shared, the two corners are private to their contacts
    assert line.parameters == ("wall_c", "wall_s", "br_x", "br_y", "wall_d", "tr_x", "tr_y")
    assert len(line.constraints) == 1 and str(line.constraints[0]) == "wall_c**2 + wall_s**2 - 1"


def test_single_contact_states_keep_the_library_model(fig3):
    states = compose_task(fig3)
    assert [cs.model.name for cs in states] == ["paper-Cprime", "paper-D"]
    assert states[0].task_of["p3"] == "cos_theta" and states[1].local_of("cos_theta") == "q3"


def test_held_sensor_becomes_a_known_circle_pair():
    task = _task([{"name": "a", "contacts": [{"model": "paper-A"}]}], sensors=["x", "y"])
    cs = compose_task(task)[0]
    assert cs.model.sensors == ("x", "y") and cs.model.angles == ()
    assert cs.known == ("held_cos_theta", "held_sin_theta")
    assert "held_cos_theta**2 + held_sin_theta**2 - 1" in map(str, cs.model.constraints)


# -- analysis: known answers ------------------------------------------------------------------

def test_fig3_is_infeasible_with_the_witness_of_eq27(fig3_result):
    r = fig3_result
    assert r.feasibility is Feasibility.INFEASIBLE
    for s in r.states:
        assert s.identifiable is True  # C' and D are (locally) identifiable (Example 3)
    pair = r.pair("front-face", "side-face")
    assert pair.verdict.value == "indistinguishable" and pair.given == {}
    witness = pair.evidence["witness"]
    # eq. (27): p1 = q1, p2 = q2, p3 = -q4, p4 = q3, p7..p10 = q7..q10, in either direction
    expected = {"q1": "p1", "q2": "p2", "q3": "p4", "q4": "-p3", "q7": "p7", "q8": "p8",
                "q9": "p9", "q10": "p10"}
    reverse = {"p1": "q1", "p2": "q2", "p3": "-q4", "p4": "q3", "p7": "q7", "p8": "q8",
               "p9": "q9", "p10": "q10"}
    assert witness in (expected, reverse)
    assert r.classes == [["front-face", "side-face"]]


def test_fig3_remedy_is_the_known_angle_of_eq28(fig3, fig3_result, source):
    (failure,) = fig3_result.failures
    known = [m for m in failure.remedies if m.kind is RemedyKind.KNOWN_PARAMETER]
    assert [m.change for m in known] == [{"known": ["cos_theta", "sin_theta"]}]
    (check,) = known[0].checks
    assert check.verdict == "distinguishable" and check.given == {"p3": "q3", "p4": "q4"}
    # the vertex position (p7-p9 = q7-q9) known does not help: eq. (27) keeps it
    assert failure.tried >= 4
    fixed = analyse_task(apply_remedy(fig3, known[0]), source=source)
    assert fixed.feasibility is Feasibility.FEASIBLE
    assert fixed.pair("front-face", "side-face").given == {"p3": "q3", "p4": "q4"}


def test_example1_vertex_edge_and_edge_vertex_are_distinguishable(ex1_result):
    r = ex1_result
    assert r.feasibility is Feasibility.FEASIBLE and r.failures == []
    # Definition 4: globally identifiable; from data (Definition 2): the normal's sign is not
    # seen (F and -F have one zero set), 2 solutions, still identifiable
    assert [s.coefficient_verdict.value for s in r.states] == ["globally_identifiable"] * 2
    assert [s.verdict.value for s in r.states] == ["locally_identifiable"] * 2
    pair = r.pair("vertex-edge", "edge-vertex")
    assert pair.verdict.value == "distinguishable" and pair.uniform_verdict.value == \
        "distinguishable"
    assert r.classes == [["vertex-edge"], ["edge-vertex"]]


def test_planar_single_contact_states_are_distinguishable(planar_result):
    r = planar_result
    # the line state (two corners of the peg's side on the wall) is unidentifiable from data:
    # the contacts are never observed apart, the peg slides along the wall (dimension 3)
    assert [s.identifiable for s in r.states] == [True, True, True, False]
    assert [s.coefficient_verdict.value for s in r.states] == ["globally_identifiable"] * 4
    assert r.states[3].evidence["data"]["dimension"] == 3
    singles = [s.name for s in r.states if len(s.contacts) == 1]
    assert singles == ["one-point-corner", "one-point-side"]
    pair = r.pair(*singles)
    assert pair.verdict.value == "distinguishable" and pair.evidence["model_a"] in (
        "paper-A", "paper-B")
    assert pair.evidence["certificate"]  # a contradiction certificate, as in Example 1


def test_nested_states_are_indistinguishable_by_definition3(planar_result):
    pair = planar_result.pair("one-point-corner", "two-point")
    assert pair.verdict.value == "indistinguishable" and pair.evidence["nested"]
    # the witness restricts the two-point state's parameters to the corner contact
    assert pair.evidence["witness"] == {"p1": "wall_c", "p2": "wall_s", "p3": "br_x",
                                        "p4": "br_y", "p5": "wall_d"}
    assert planar_result.feasibility is Feasibility.INFEASIBLE


def test_counting_contacts_separates_nested_states(planar, budget_source):
    r = analyse_task(planar, source=budget_source, count_observed=True)
    assert r.pair("one-point-corner", "two-point").distinguishable
    assert r.pair("one-point-corner", "line").evidence["by_contact_count"]
    assert r.count_observed and r.engine_calls == 0


def test_adjacent_pairs_are_exactly_the_transition_edges(planar, budget_source):
    r = analyse_task(planar, pairs="adjacent", source=budget_source, remedies=False)
    assert r.pairs_scope is PairScope.ADJACENT
    checked = {frozenset((p.a, p.b)) for p in r.pairs}
    assert checked == {frozenset(t) for t in planar.transitions}
    assert len(r.pairs) == len(checked)  # a transition and its reverse are one test
    assert all(p.adjacent for p in r.pairs)
    assert r.matrix["one-point-side"]["line"] == "not_checked"


KNOWN_WALLS = yaml.safe_load((REPO / "tests" / "data" / "tasks" / "known-walls.yaml").read_text())


@pytest.mark.parametrize("case", KNOWN_WALLS["cases"], ids=lambda c: "+".join(c["known"]) or "none")
def test_a_parameter_known_in_one_state_is_known_when_the_other_is_tried(source, case):
    """Two walls with known normals tell their states apart; one free normal does not."""
    task = task_from_mapping({**KNOWN_WALLS["task"], "known": case["known"]})
    analysis = analyse_task(task, source=source, remedies=False)
    (pair,) = analysis.pairs
    assert pair.verdict.value == case["verdict"], pair.reason
    assert pair.coefficient_verdict.value == case["verdict"]
    if "reason" in case:
        assert pair.reason == case["reason"]
    if case["known"]:
        assert any("known constant" in n for n in analysis.notes)


def test_reduced_parameterization_of_model_c_is_model_cprime(source):
    """Example 3: C is unidentifiable; C' is C with p5 = 1, p6 = 0 (eq. 23)."""
    assert catalogue_variants(ModelRegistry(), "paper-C") == [
        ("paper-Cprime", {"p5": 1, "p6": 0})]
    task = _task([{"name": "vertex-face", "contacts": [{"model": "paper-C"}]}], dimension=3)
    r = analyse_task(task, source=source)
    state = r.states[0]
    assert state.verdict.value == "unidentifiable" and state.evidence["dimension"] == 1
    (failure,) = r.failures
    reduced = [m for m in failure.remedies if m.kind is RemedyKind.REDUCED_PARAMETERIZATION]
    changes = [m.change["contacts"][0] for m in reduced]
    assert {"state": "vertex-face", "contact": 0, "model": "paper-Cprime"} in changes
    fixed = next(m for m in reduced if "fixed" in m.change["contacts"][0])
    assert fixed.change["contacts"][0]["fixed"] == {"p5": 1, "p6": 0}
    assert fixed.equivalent_model == "paper-Cprime"
    known = {tuple(m.change["contacts"][0]["known"]) for m in failure.remedies
             if m.kind is RemedyKind.KNOWN_PARAMETER}
    assert ("p5", "p6") in known  # knowing the third angle also pins the rotation


def test_added_sensor_remedy_for_a_held_angle(source):
    """Hand derivation in the module docstring: A with theta held is unidentifiable (dim 2)."""
    task = _task([{"name": "corner", "contacts": [{"model": "paper-A"}]}], sensors=["x", "y"])
    r = analyse_task(task, source=source)
    state = r.states[0]
    assert state.verdict.value == "unidentifiable" and state.evidence["dimension"] == 2
    sensor = [m for m in r.failures[0].remedies if m.kind is RemedyKind.ADDED_SENSOR]
    assert [m.change for m in sensor] == [{"sensors": ["theta"]}]
    # re-checked at the data level: A with theta measured, up to the sign of its normal
    assert sensor[0].checks[0].verdict == "locally_identifiable"


def test_every_remedy_is_verified_by_reanalysis(shipped_results, source, budget_source):
    tasks = {p.name: load_task(p) for p in SHIPPED}
    seen = 0
    for name, r in shipped_results.items():
        for failure in r.failures:
            for remedy in failure.remedies:
                assert remedy.verified and all(c.passed for c in remedy.checks)
                if _budgeted(name):
                    continue  # the whole remedied task would be new rows (minutes): the
                    # remedy's own re-checks above are what the search recorded
                again = analyse_task(apply_remedy(tasks[name], remedy), remedies=False,
                                     source=_source_for(name, source, budget_source))
                if failure.kind == "state":
                    assert again.state(failure.states[0]).identifiable is True
                else:
                    assert again.pair(*failure.states).distinguishable
                seen += 1
    assert seen >= 1


def test_result_round_trips_through_json(shipped_results):
    for r in shipped_results.values():
        again = TaskAnalysis.from_json(r.to_json())
        assert again == r
        data = r.to_dict()
        assert {"states", "pairs", "matrix", "classes", "feasibility", "failures",
                "graph"} <= set(data)
        assert [n["id"] for n in data["graph"]["nodes"]] == [s["name"] for s in data["states"]]


def test_second_run_needs_no_engine_call(shipped_results, source, budget_source):
    for path in SHIPPED:
        r = analyse_task(load_task(path), source=_source_for(path, source, budget_source))
        assert r.engine_calls == 0 and r.computed == 0, path.name
        assert r.feasibility == shipped_results[path.name].feasibility


# -- export and command line ----------------------------------------------------------------

def test_export_formats(fig3_result, tmp_path):
    g = nx.read_graphml(write_export(export_text(fig3_result, "graphml"), tmp_path / "g.graphml"))
    assert set(g.nodes) == {"front-face", "side-face"}
    assert set(g.edges) == {("front-face", "side-face"), ("side-face", "front-face")}
    assert g.nodes["front-face"]["identifiability"] == "locally_identifiable"
    dot = export_text(fig3_result, "dot")
    assert dot.startswith('digraph "fig3-vertex-two-faces"')
    assert '"front-face" -> "side-face" [label="indistinguishable"' in dot
    data = json.loads(export_text(fig3_result, "json"))
    assert data["feasibility"] == "infeasible" and len(data["edges"]) == 2


def _cli(*args, base):
    env = dict(os.environ, CAS_PLUGIN_USER_BASE=str(base),
               PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    return subprocess.run([sys.executable, "-m", "cas_plugin.cli", *map(str, args)], cwd=REPO,
                          env=env, capture_output=True, text=True, timeout=300)


def test_cli_analyse_every_shipped_task_from_a_warm_base(shipped_results, base_path):
    """A fresh process per task: every verdict is read from the base (zero engine calls)."""
    for path in SHIPPED:
        budget = PLANAR_BUDGET if _budgeted(path) else 0
        proc = _cli("task", "analyse", path, "--json", "--budget", budget, base=base_path)
        assert proc.returncode == 0, proc.stderr
        data = json.loads(proc.stdout)
        assert data["engine_calls"] == 0 and data["task"] == shipped_results[path.name].task
        assert data["feasibility"] == shipped_results[path.name].feasibility.value


def _main(capsys, *args):
    from cas_plugin.cli import main

    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_text_export_and_errors(shipped_results, base_path, tmp_path, capsys):
    fig3 = TASKS / "fig3-vertex-two-faces.yaml"
    code, text, _ = _main(capsys, "task", "analyse", fig3, "--budget", 0, "--base", base_path)
    assert code == 0 and "feasibility: INFEASIBLE" in text
    assert "make the task parameters cos_theta, sin_theta known" in text
    assert "re-checked: distinguishability of front-face | side-face: distinguishable" in text
    out = tmp_path / "fig3.dot"
    code, _, _ = _main(capsys, "task", "export", fig3, "--format", "dot", "-o", out,
                       "--budget", 0, "--base", base_path)
    assert code == 0 and out.read_text().startswith("digraph")
    code, text, _ = _main(capsys, "task", "export", fig3, "--format", "json", "--budget", 0,
                          "--base", base_path)
    assert code == 0 and json.loads(text)["nodes"][0]["id"] == "front-face"
    bad = _write(tmp_path, _with(transitions=[["a", "nowhere"]]))
    code, _, err = _main(capsys, "task", "analyse", bad, "--base", base_path)
    assert code == 2 and "transitions[0]" in err and "nowhere" in err


# -- the spatial peg-in-hole task -------------------------------------------------------------

def _rot(axis, a):
    import numpy as np

    c, s = np.cos(a), np.sin(a)
    return {"z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]])}[axis]


def test_peg_in_hole_3d_seated_pose_satisfies_every_state():
    """An independent placement (numpy rotations): the peg seated in the corner of walls 1 and
    2 touches everything every state names, so each state's equations vanish there."""
    import numpy as np

    states = compose_task(load_task(TASKS / "peg-in-hole-3d.yaml"))
    yaw, hole = 0.3, np.array([0.5, -0.2, 0.1])
    gz, gy, grasp = 0.4, -0.25, np.array([0.1, 0.2, -0.3])
    # seated: the peg frame is the hole frame shifted by (1, 1, 0), so vertex a = (1, 1, 0)
    # sits at the corner (2, 2, 0) of the bottom and walls x = 2, y = 2
    r_g = _rot("z", yaw) @ (_rot("z", gz) @ _rot("y", gy)).T
    p_g = _rot("z", yaw) @ np.array([1, 1, 0]) + hole - r_g @ grasp
    beta = -np.arcsin(r_g[2, 0])
    alpha, gamma = np.arctan2(r_g[1, 0], r_g[0, 0]), np.arctan2(r_g[2, 1], r_g[2, 2])
    assert np.allclose(_rot("z", alpha) @ _rot("y", beta) @ _rot("x", gamma), r_g)
    task_values = dict(c_yaw=np.cos(yaw), s_yaw=np.sin(yaw), hole_x=hole[0], hole_y=hole[1],
                       hole_z=hole[2], c_gz=np.cos(gz), s_gz=np.sin(gz), c_gy=np.cos(gy),
                       s_gy=np.sin(gy), grasp_x=grasp[0], grasp_y=grasp[1], grasp_z=grasp[2],
                       x=p_g[0], y=p_g[1], z=p_g[2], alpha=alpha, beta=beta, gamma=gamma)
    assert [len(cs.model.equations) for cs in states] == [1, 2, 3, 6, 9]
    for cs in states:
        at = {sympy.Symbol(n): task_values[cs.task_of.get(n, n)]
              for n in cs.model.parameters + cs.model.sensors}
        for e in cs.model.equations + cs.model.constraints:
            assert abs(float(e.subs(at))) < 1e-12, (cs.name, e)


def test_a_state_leaves_out_the_shared_parameters_it_does_not_see():
    """On the hole's bottom neither the hole's horizontal position nor its yaw enter."""
    states = {cs.name: cs for cs in compose_task(load_task(TASKS / "peg-in-hole-3d.yaml"))}
    bottom = set(states["face-bottom"].task_of.values())
    assert bottom == {"hole_z", "c_gz", "s_gz", "c_gy", "s_gy", "grasp_x", "grasp_y", "grasp_z"}
    assert len(states["face-bottom"].model.constraints) == 2  # the yaw's circle went too
    assert {"hole_x", "hole_y", "c_yaw", "s_yaw"} <= set(states["seated"].task_of.values())
    # a private parameter that vanishes is still refused
    bottom = {"ce_y": 1, "se_y": 0, "ce_x": 1, "se_x": 0, "de": 0, "vm_x": 1, "vm_y": 1, "vm_z": 0}
    task = _task([{"name": "a", "contacts": [{"model": "3d-vertex-face-env3t-obj2t",
                                              "fixed": bottom}]}], dimension=3)
    with pytest.raises(ModelError, match="appears in no equation") as err:
        compose_task(task)
    assert "te_x" in str(err.value)


@pytest.mark.parametrize("state, free, manifold", [
    # one vertex on the bottom: the vertex in the gripper (3) and the bottom's height (1) of
    # 6 parameter degrees of freedom (8 unknowns, 2 circles)
    ("vertex-bottom", 2, 5),
    # the bottom face sliding on the bottom: its normal in the gripper fixes both grasp
    # angles (2) and the height (1) is seen: 3 of 6 free
    ("face-bottom", 3, 3),
    # sliding along the bottom-wall corner: the orientation fixes yaw and both grasp angles
    # (3), the line of motion adds 2 translations: 4 of 9 free
    ("two-faces", 4, 1),
    # seated: one pose (6 numbers) for 9 degrees of freedom: 3 free
    ("seated", 3, 0),
])
def test_peg_in_hole_3d_states_observe_what_a_hand_count_says(shipped_results, state, free,
                                                               manifold):
    s = shipped_results["peg-in-hole-3d.yaml"].state(state)
    assert s.status == "ok" and s.identifiable is False
    assert s.evidence["data"]["dimension"] == free
    assert s.evidence["data"]["manifold_dimension"] == manifold


# -- force-torque sensing (paper Section 6) ---------------------------------------------------

@pytest.mark.parametrize("sensors, field, words", [
    (["wrench"], "sensors", "a task measures the pose"),
    (["pose", "x"], "sensors", "listed twice"),
    (["pose", "force"], "sensors[1]", "not a sensor"),
])
def test_sensor_groups_are_validated(tmp_path, sensors, field, words):
    data = _with(sensors=sensors)
    with pytest.raises(ModelError, match=words) as err:
        load_task(_write(tmp_path, data))
    assert err.value.field == field


def test_pose_and_wrench_sensors_round_trip():
    task = load_task(TASKS / "cube-in-corner-ft.yaml")
    assert task.wrench and task.sensors == ("x", "y", "z", "alpha", "beta", "gamma")
    assert task.to_mapping()["sensors"] == ["pose", "wrench"]
    assert task_from_mapping(task.to_mapping(), registry=task.registry) == task
    pose = load_task(TASKS / "cube-in-corner.yaml")
    assert not pose.wrench and pose.with_sensors(["wrench"]).wrench


def test_wrench_states_add_six_minus_rank_equations():
    """Hand-derived ranks of the contact wrenches (forces along the normals through the points):
    one vertex 1, an edge 2, a face 3 (f_z, m_x, m_y); face + edge on a wall 5 (a wall edge of
    independent vertices is not vertical, so it adds f_x and m_z); face + face 5 (f_y = 0
    only); the three faces of the corner 6: no wrench equation at all."""
    states = compose_task(load_task(TASKS / "cube-in-corner-ft.yaml"))
    assert [len(cs.model.equations) - cs.spans[-1][1] for cs in states] == [5, 4, 3, 1, 1, 1, 1, 0]
    assert all(cs.model.name.endswith("-ft") for cs in states)
    assert all(cs.model.sensors[-6:] == ("f_x", "f_y", "f_z", "m_x", "m_y", "m_z") for cs in states)


def test_nested_states_are_not_assumed_indistinguishable_with_a_wrench_sensor():
    from cas_plugin.task.decisions import nested_witness

    pose = {cs.name: cs for cs in compose_task(load_task(TASKS / "cube-in-corner.yaml"))}
    ft = {cs.name: cs for cs in compose_task(load_task(TASKS / "cube-in-corner-ft.yaml"))}
    assert nested_witness(pose["vertex-floor"], pose["edge-floor"]) is not None
    assert nested_witness(ft["vertex-floor"], ft["edge-floor"]) is None


def test_a_model_without_lines_of_action_cannot_be_sensed_by_force(tmp_path):
    (tmp_path / "my_models").mkdir()
    (tmp_path / "my_models" / "line.yaml").write_text(yaml.safe_dump({
        "name": "my-line", "sensors": ["theta", "x", "y"], "angles": ["theta"],
        "parameters": ["d"], "equations": ["x - d"]}))
    path = _write(tmp_path, {"name": "t", "dimension": 2, "models": ["my_models"],
                             "sensors": ["pose", "wrench"],
                             "states": [{"name": "a", "contacts": [{"model": "my-line"}]}]})
    with pytest.raises(ModelError, match="carries no lines of action") as err:
        compose_task(load_task(path))
    assert err.value.field == "states[0].contacts[0].model" and err.value.value == "my-line"


def test_cube_with_force_torque_decides_every_nested_pair(shipped_results):
    """Pose alone: 24 of 28 pairs nested, hence indistinguishable.  With the wrench each is
    decided by the engine at the data level: the states of different wrench spans are
    distinguishable; an edge and a face on the same wall (above the floor face) are not -- the
    wall edge of independent vertices is generically not vertical, so its wrenches already span
    f_x, m_y and m_z, as the face's do (both leave f_y = 0 only)."""
    pose = shipped_results["cube-in-corner.yaml"]
    ft = shipped_results["cube-in-corner-ft.yaml"]
    nested = [(p.a, p.b) for p in pose.pairs if p.evidence.get("nested")]
    assert len(nested) == 24
    same_wall = {("face-floor-edge-wall1", "face-floor-face-wall1"),
                 ("face-floor-edge-wall2", "face-floor-face-wall2")}
    for a, b in nested:
        p = ft.pair(a, b)
        assert p.status == "ok" and not p.evidence.get("nested")
        assert p.distinguishable is ((a, b) not in same_wall), (a, b)
        if p.distinguishable:
            assert p.evidence["data"]["directions"], (a, b)  # certificates per direction


def test_fig3_with_force_torque_stays_indistinguishable(shipped_results):
    """The 90-degree rotation of Example 4 maps the wrench too (normal through the same vertex)."""
    r = shipped_results["fig3-vertex-two-faces-ft.yaml"]
    assert r.pair("front-face", "side-face").distinguishable is False
    assert r.feasibility is Feasibility.INFEASIBLE


def test_a_wrist_force_torque_sensor_is_a_verified_remedy_for_nested_states(shipped_results):
    r = shipped_results["cube-in-corner.yaml"]
    nested = [f for f in r.failures if f.kind == "pair" and "nested" in " ".join(f.notes)]
    assert nested
    remedied = [f for f in nested if any(m.change == {"sensors": ["wrench"]} for m in f.remedies)]
    # exactly the pairs the wrench models tell apart (see the test above)
    assert len(remedied) == 22


def test_a_result_stored_under_other_names_names_the_models_asked_for(tmp_path):
    # rows are keyed by content: a remedy's twin and the state of another task with the same
    # equations share one row, computed under the names of whichever came first
    spec = {"sensors": ["x", "y"], "parameters": ["a", "b"], "equations": ["a*x + b*y - 1"]}
    first = [model_from_mapping({**spec, "name": n}) for n in ("first-a", "first-b")]
    again = [model_from_mapping({**spec, "name": n}) for n in ("task.twin-a", "task.twin-b")]
    source = VerdictSource(open_base(tmp_path / "user.sqlite"), budget=None)
    stored = source.distinguishability(*first)
    assert stored.computed and "first-a" in json.dumps(stored.data)
    for _ in range(2):  # found by content, then by the names it indexed
        out = source.distinguishability(*again)
        text = json.dumps(out.data)
        assert not out.computed and out.data["verdict"] == stored.data["verdict"]
        assert "first-a" not in text and "first-b" not in text
        assert "task.twin-a" in text and "task.twin-b" in text

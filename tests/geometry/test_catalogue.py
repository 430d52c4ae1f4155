"""The principal-contact catalogue: spec, generation, the committed files and their verdicts."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import sympy
import yaml

from cas_plugin import cli
from cas_plugin.errors import GeometryError, ModelError
from cas_plugin.geometry.catalogue import (HEADER, catalogue_entries, catalogue_models, default_catalogue_dir,
                                           default_spec_path, generate_catalogue)
from cas_plugin.geometry.wrench import WRENCH_SENSORS, force_torque
from cas_plugin.model.contact_model import dump_model, load_model, model_from_mapping

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "library" / "paper"
NAME = re.compile(r"^[23]d-[a-z]+-[a-z]+-env(k|\dt?)-obj(k|\dt?)(-[a-z0-9-]+)?$")


@pytest.fixture(scope="module")
def models():
    return {m.name: m for m in catalogue_models()}


def test_catalogue_has_enough_systematically_named_models(models):
    assert len(models) >= 20
    for name, m in models.items():
        assert NAME.match(name), name
        assert m.description.count("Unknown:") == 1, name
        assert "Derived by cas_plugin.geometry" in m.source
    # every principal contact and every formation of the issue is present
    slugs = {n.split("-env")[0] for n in models}
    assert slugs == {"2d-vertex-edge", "2d-edge-vertex", "3d-vertex-face", "3d-face-vertex",
                     "3d-edge-edge", "2d-edge-edge", "3d-edge-face", "3d-face-edge",
                     "3d-face-face"}


# catalogue model -> (paper file, the paper's name of each of its parameters, in order)
PAPER_VARIANTS = {
    "2d-vertex-edge-env1t-obj0t": ("A", "p1 p2 p5 p3 p4"),
    "2d-edge-vertex-env0t-obj1t": ("B", "q3 q4 q1 q2 q5"),
    "3d-vertex-face-env3t-obj0t": ("C", "p1 p2 p3 p4 p5 p6 p10 p7 p8 p9"),
    "3d-vertex-face-env2t-obj0t": ("Cprime", "p1 p2 p3 p4 p10 p7 p8 p9"),
    "3d-vertex-face-env2t-obj0t-normal-x": ("D", "q1 q2 q3 q4 q10 q7 q8 q9"),
}


@pytest.mark.parametrize("name", sorted(PAPER_VARIANTS))
def test_paper_variants_are_the_paper_models(models, name):
    paper, names = PAPER_VARIANTS[name]
    ours, theirs = models[name], load_model(PAPER / f"{paper}.yaml")
    rename = {sympy.Symbol(a): sympy.Symbol(b) for a, b in zip(ours.parameters, names.split())}
    assert sympy.expand(ours.equations[0].xreplace(rename) - theirs.equations[0]) == 0
    assert {sympy.expand(h.xreplace(rename)) for h in ours.constraints} == \
        {sympy.expand(h) for h in theirs.constraints}
    entry = {e.name: e for e in catalogue_entries()}[name]
    assert f"eq. ({ {'A': 12, 'B': 13, 'C': 19, 'Cprime': 23, 'D': 24}[paper] })" in entry.paper


def test_eq28_variant_declares_the_angle_known(models):
    m = models["3d-vertex-face-env1t-obj0t-known-ry"]
    assert m.known == ("ce_y", "se_y") and "Known to the estimator" in m.description


def test_formations_have_one_equation_per_point_contact(models):
    counts = {"2d-edge-edge": 2, "3d-edge-face": 2, "3d-face-edge": 2, "3d-face-face": 3}
    for name, m in models.items():
        slug = name.split("-env")[0]
        pose = len(m.equations) - FORCE_TORQUE[name[:-3]] if name.endswith("-ft") else len(m.equations)
        assert pose == counts.get(slug, 1) == len(m.wrenches), name


# --- the committed files -----------------------------------------------------------------------

def _snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_committed_catalogue_is_current(tmp_path):
    # what CI checks (`cas-plugin library generate && git status --porcelain library/`), in a
    # fresh process with another hash seed, so no ordering may depend on the process
    env = dict(os.environ, PYTHONHASHSEED="12345")
    subprocess.run([sys.executable, "-m", "cas_plugin.cli", "library", "generate", "--out",
                    str(tmp_path / "cat")], cwd=REPO, env=env, check=True, capture_output=True)
    assert _snapshot(tmp_path / "cat") == _snapshot(default_catalogue_dir())


def test_generation_is_deterministic_and_idempotent(tmp_path):
    out = tmp_path / "cat"
    generate_catalogue(out)
    first = _snapshot(out)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    generate_catalogue(out)
    assert _snapshot(out) == first
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == stamps  # nothing rewritten
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left over
    assert all(p.stat().st_mode & 0o777 == 0o644 for p in out.iterdir())


def test_index_has_one_line_per_model(models):
    lines = [ln for ln in (default_catalogue_dir() / "index.yaml").read_text().splitlines()
             if not ln.startswith("#")]
    rows = [yaml.safe_load(ln[2:]) for ln in lines]
    assert [r["name"] for r in rows] == list(models)
    for r in rows:
        assert (default_catalogue_dir() / r["file"]).is_file()
        assert r["unknowns"] == len(models[r["name"]].unknowns)


def test_generated_files_load_to_the_built_models(models):
    for name, m in models.items():
        path = default_catalogue_dir() / f"{name}.yaml"
        text = path.read_text()
        assert text == HEADER + dump_model(m)
        assert load_model(path) == m


# --- identifiability of every catalogue model, from the command line ---------------------------

G, L, U = "globally_identifiable", "locally_identifiable", "unidentifiable"
# Hand derivation, by rule:
#  * planar: F_x, F_y give the edge normal (a unit vector: one angle, unique); the positions
#    and offsets enter linearly with non-singular coefficients -> global (eqs. 14-15).
#  * a direction fixed by two unknown angles Rz(a) Ry(b) u (face normal u = e_z or e_x, edge
#    direction u = e_x) is double-covered by (a, b) -> (a + pi, -b) or (a + pi, pi - b):
#    two solutions per such chart, all else linear -> local, 2^charts solutions.
#  * a third angle about the same direction (Rx) is a one-parameter family -> unidentifiable.
#  * a known angle leaves one unknown angle, fixed by the direction -> no double cover.
#  * face-face with the object pose unknown: three non-collinear vertices fix the rotation
#    matrix; the Z-Y-X chart covers it twice, (a, b, c) -> (a + pi, pi - b, c + pi) -> 2;
#    with the face unknown too its normal chart doubles that -> 4.
#  * edge-edge with both edges unknown: both direction charts (2 x 2), and a reflection of
#    both edges in a common plane only flips the sign of F = (d_m x d_e).(p_m - p_e), which
#    the coefficients (shared up to sign) cannot see -> 8.
EXPECTED = {
    "2d-vertex-edge-env1t-obj0t": (G, 1), "2d-vertex-edge-env1t-objk": (G, 1),
    "2d-vertex-edge-envk-obj0t": (G, 1), "2d-vertex-edge-env0t-obj0t-known-angle": (G, 1),
    "2d-edge-vertex-env0t-obj1t": (G, 1), "2d-edge-vertex-env0t-objk": (G, 1),
    "2d-edge-vertex-envk-obj1t": (G, 1), "2d-edge-vertex-env0t-obj0t-known-angle": (G, 1),
    "2d-edge-edge-env1t-obj1t": (G, 1), "2d-edge-edge-env1t-objk": (G, 1),
    "3d-vertex-face-env3t-obj0t": (U, None), "3d-vertex-face-env2t-obj0t": (L, 2),
    "3d-vertex-face-env2t-obj0t-normal-x": (L, 2), "3d-vertex-face-env2t-objk": (L, 2),
    "3d-vertex-face-envk-obj0t": (G, 1), "3d-vertex-face-env1t-obj0t-known-ry": (G, 1),
    "3d-face-vertex-env0t-obj3t": (U, None), "3d-face-vertex-env0t-obj2t": (L, 2),
    "3d-face-vertex-env0t-objk": (G, 1), "3d-face-vertex-envk-obj2t": (L, 2),
    "3d-edge-edge-env2t-objk": (L, 2), "3d-edge-edge-envk-obj2t": (L, 2),
    "3d-edge-edge-env2t-obj0t": (L, 2), "3d-edge-edge-env3t-objk": (U, None),
    "3d-edge-face-env2t-obj2t": (L, 4), "3d-edge-face-env1t-obj2t-known-ry": (L, 2), "3d-edge-face-env2t-obj0t": (L, 2),
    "3d-edge-face-envk-obj2t": (L, 2), "3d-face-edge-env2t-obj2t": (L, 4),
    "3d-face-face-envk-obj3t": (L, 2), "3d-face-face-env2t-obj0t": (L, 2),
    # restored with the modular decisions (issue 15)
    "3d-face-face-env2t-obj3t": (L, 4), "3d-edge-edge-env2t-obj2t": (L, 8),
    # both poses unknown (peg-in-hole-3d): 16 unknowns, 5 circles (11 degrees of freedom); one
    # equation shows the world normal (2), the offset along it (1) and the vertex in the
    # gripper (3): 5 free
    "3d-vertex-face-env3t-obj2t": (U, None),
}
FREE = {"3d-vertex-face-env3t-obj2t": 5}  # the dimension of an unidentifiable model (else 1)


def test_every_model_has_a_hand_derived_expectation(models):
    assert set(EXPECTED) | {f"{n}-ft" for n in FORCE_TORQUE} == set(models)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_identify_works_on_every_generated_file(name, capsys):
    code = cli.main(["identify", str(default_catalogue_dir() / f"{name}.yaml"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert (out["verdict"], out["solutions"]) == EXPECTED[name]
    assert out["second_point"]["agrees"] is True
    if out["verdict"] == U:
        assert out["dimension"] == FREE.get(name, 1)
    if out["solutions"] and out["solutions"] > 1:
        assert out["symmetries"] and all(s["proved"] for s in out["symmetries"])


# --- the command and bad specs -------------------------------------------------------------------

def test_cli_generate_writes_the_catalogue(tmp_path, capsys):
    assert cli.main(["library", "generate", "--out", str(tmp_path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["models"]) == len(EXPECTED) + len(FORCE_TORQUE) and Path(data["index"]).is_file()


def _spec(tmp_path, families) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({"families": families}))
    return path


VERTEX_FACE = {"contact": "vertex-face",
               "env": {"rotation": {"z": "u"},
                       "features": [{"kind": "face", "normal": [0, 0, 1], "offset": "u"}]},
               "obj": {"features": [{"kind": "vertex", "point": ["u", "u", "u"]}]}}


def test_bad_geometry_in_the_spec_names_file_and_field(tmp_path, capsys):
    bad = dict(VERTEX_FACE, variants=[{"set": {"env.features.0.normal": [0, 0, 2]}}])
    spec = _spec(tmp_path, [bad])
    with pytest.raises(GeometryError) as exc:
        generate_catalogue(tmp_path / "out", spec)
    assert exc.value.path == str(spec)
    assert exc.value.field == "families[0].variants[0].env.features[0].normal"
    assert "unit vector" in str(exc.value)
    assert not (tmp_path / "out").exists()  # nothing is written for a bad spec
    assert cli.main(["library", "generate", "--out", str(tmp_path / "o"), "--spec",
                     str(spec)]) == cli.EXIT_BAD_INPUT
    assert "unit vector" in capsys.readouterr().err


@pytest.mark.parametrize("family, field, message", [
    (dict(VERTEX_FACE, contact="vertex-sphere"), "families[0].contact", "unknown contact"),
    (dict(VERTEX_FACE, variants=[{"set": {"env.features.3.normal": [1, 0, 0]}}]),
     "families[0].variants[0].set", "no such list entry"),
    (dict(VERTEX_FACE, variants=[{"known": ["table"]}]), "families[0].variants[0].known",
     "starts with env or obj"),
    (dict(VERTEX_FACE, variants=[{}, {}]), "families[0].variants[1].tag", "same name"),
    (dict(VERTEX_FACE, variants=[{"colour": "red"}]), "families[0].variants[0].colour",
     "unknown variant field"),
    (dict(VERTEX_FACE, env={"features": [{"kind": "cylinder"}]}),
     "families[0].variants[0].env.features[0].kind", "unknown feature kind"),
])
def test_bad_specs_are_rejected(tmp_path, family, field, message):
    spec = _spec(tmp_path, [family])
    with pytest.raises(ModelError, match=message) as exc:
        catalogue_models(spec)
    assert exc.value.field == field and exc.value.path == str(spec)


def test_models_dropped_from_the_spec_are_removed(tmp_path):
    out = tmp_path / "out"
    two = dict(VERTEX_FACE, variants=[{}, {"known": ["obj"]}])
    generate_catalogue(out, _spec(tmp_path, [two]))
    assert sorted(p.name for p in out.iterdir()) == [
        "3d-vertex-face-env1t-obj0t.yaml", "3d-vertex-face-env1t-objk.yaml", "index.yaml"]
    (out / "notes.yaml").write_text("mine\n")  # not ours: never touched
    generate_catalogue(out, _spec(tmp_path, [dict(VERTEX_FACE, variants=[{}])]))
    assert sorted(p.name for p in out.iterdir()) == [
        "3d-vertex-face-env1t-obj0t.yaml", "index.yaml", "notes.yaml"]


def test_default_paths_point_into_the_repository():
    assert default_spec_path() == REPO / "library" / "catalogue_spec.yaml"
    assert default_catalogue_dir() == REPO / "library" / "principal_contacts"


# --- the force-torque modality ---------------------------------------------------------------

# the principal variant of every family but the crossing edges (see the spec) has a wrench
# twin; the number of its wrench equations is 6 - r (planar 3 - r), r the rank of its contact
# wrenches: one contact 1, an edge's two vertices 2, a face's three vertices 3 (forces along n
# through points of a plane: f along n and the moment orthogonal to n)
FORCE_TORQUE = {
    "2d-vertex-edge-env1t-obj0t": 2, "2d-edge-vertex-env0t-obj1t": 2, "2d-edge-edge-env1t-obj1t": 1,
    "3d-vertex-face-env3t-obj0t": 5, "3d-face-vertex-env0t-obj3t": 5, "3d-edge-face-env2t-obj2t": 4,
    "3d-face-edge-env2t-obj2t": 4, "3d-face-face-envk-obj3t": 3,
}


@pytest.mark.parametrize("name", sorted(FORCE_TORQUE))
def test_wrench_twins_add_the_wrench_sensors_and_six_minus_rank_equations(models, name):
    pose, ft = models[name], models[name + "-ft"]
    wrench = WRENCH_SENSORS[3 if name.startswith("3d") else 2]
    assert ft.sensors == pose.sensors + wrench and ft.parameters == pose.parameters
    assert ft.equations[:len(pose.equations)] == pose.equations
    assert len(ft.equations) - len(pose.equations) == FORCE_TORQUE[name]
    # the same mathematics as the wrench model built from the pose model's lines of action
    assert ft.equations == force_torque(pose).equations
    # the lines of action are no part of the pose model's hash (its rows stay valid)
    assert "wrenches" not in pose.canonical_text() and len(pose.wrenches) == len(pose.equations)


def test_lines_of_action_ride_along_and_round_trip(models):
    m = models["3d-vertex-face-env2t-obj0t"]
    (force, point, direction), = m.wrenches
    assert force == direction and tuple(map(str, force)) == ("ce_z*se_y", "se_y*se_z", "ce_y")
    assert model_from_mapping(m.to_mapping()) == m


def test_bad_modalities_are_rejected(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text("families:\n- contact: vertex-edge\n"
                    "  env: {rotation: {z: u}, features: [{kind: edge, direction: [1, 0], offset: u}]}\n"
                    "  obj: {features: [{kind: vertex, point: [u, u]}]}\n"
                    "  variants: [{modalities: [pose, force]}]\n")
    with pytest.raises(GeometryError, match="modalities") as err:
        catalogue_entries(spec)
    assert err.value.field == "families[0].variants[0].modalities"

"""``cas-plugin library generate``: write the principal-contact catalogue."""

from __future__ import annotations

from pathlib import Path

from ..cli import emit


def _library_dir() -> Path:
    import cas_plugin

    return Path(cas_plugin.__file__).resolve().parent.parent / "library"


def register(sub, library):
    p = library.add_parser("generate", help="write the principal-contact catalogue (model files "
                                            "and index.yaml) from library/catalogue_spec.yaml")
    p.add_argument("--out", default=None,
                   help=f"output folder (default: {_library_dir() / 'principal_contacts'})")
    p.add_argument("--spec", default=None,
                   help=f"catalogue spec (default: {_library_dir() / 'catalogue_spec.yaml'})")
    p.add_argument("--json", action="store_true", help="list the written files as JSON")
    p.set_defaults(func=run_generate)


def run_generate(args) -> int:
    from ..catalogue import generate_catalogue

    paths = generate_catalogue(args.out, args.spec)
    models = [str(p) for p in paths if p.name != "index.yaml"]
    data = {"directory": str(paths[-1].parent), "models": models, "index": str(paths[-1])}
    emit(data, args.json, f"{len(models)} models and the index written to {paths[-1].parent}")
    return 0

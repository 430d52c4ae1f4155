"""``cas-plugin library generate``: write the principal-contact catalogue."""

from __future__ import annotations

from cas_plugin.cli import emit
from cas_plugin.paths import library_dir


def register(sub, library):
    p = library.add_parser("generate", help="write the principal-contact catalogue (model files "
                                            "and index.yaml) from library/catalogue_spec.yaml")
    p.add_argument("--out", default=None,
                   help=f"output folder (default: {library_dir() / 'principal_contacts'})")
    p.add_argument("--spec", default=None,
                   help=f"catalogue spec (default: {library_dir() / 'catalogue_spec.yaml'})")
    p.add_argument("--json", action="store_true", help="list the written files as JSON")
    p.set_defaults(func=run_generate)


def run_generate(args) -> int:
    from cas_plugin.geometry.catalogue import generate_catalogue

    paths = generate_catalogue(args.out, args.spec)
    models = [str(p) for p in paths if p.name != "index.yaml"]
    data = {"directory": str(paths[-1].parent), "models": models, "index": str(paths[-1])}
    emit(data, args.json, f"{len(models)} models and the index written to {paths[-1].parent}")
    return 0

"""``cas-plugin doctor``: the computation backends and report tools found on this machine."""

from __future__ import annotations

import shutil

from cas_plugin.cli import emit

# Gröbner engines measured for the modular path (issue 15, bench/engine.py); only Singular
# is used: it is a Debian package, needs no Python stack, and was the fastest installable one
OTHER_ENGINES = (("msolve", "msolve"), ("giac", "giac"), ("Macaulay2", "M2"), ("Magma", "magma"))
REPORT_TOOLS = (("latexmk (PDF reports)", "latexmk"), ("pdfinfo (PDF checks)", "pdfinfo"),
                ("Chromium (HTML rendering test)", "chromium"))


def register(sub, library):
    p = sub.add_parser("doctor", help="list the Gröbner backends and report tools found here")
    p.add_argument("--json", action="store_true", help="stable JSON on stdout")
    p.set_defaults(func=run_doctor)


def diagnose() -> dict:
    """What is installed, what ``auto`` means here, and a timed modular check."""
    import time

    import flint
    import sympy

    from cas_plugin.algebra.backends import available_backends, resolve_backend_name
    from cas_plugin.algebra.singular import INSTALL_HINT, singular_path

    info = {"backends": available_backends(), "auto": resolve_backend_name("auto"),
            "python_flint": flint.__version__, "sympy": sympy.__version__,
            "singular": singular_path(), "modular_check": None,
            "other_engines": {name: shutil.which(exe) for name, exe in OTHER_ENGINES},
            "report_tools": {name: shutil.which(exe) for name, exe in REPORT_TOOLS}}
    if info["singular"]:
        from cas_plugin.algebra.ideal import Ideal
        from cas_plugin.algebra.polys import Ring

        ring = Ring(["x", "y"])
        x, y = ring.gen("x"), ring.gen("y")
        start = time.perf_counter()
        ideal = Ideal(ring, [x**2 - 2, y**2 - 3, x * y - 1], "modular")
        unit = ideal.is_unit  # x^2 y^2 = 6 but (xy)^2 = 1: no solution
        info["modular_check"] = {"ok": unit is True,
                                 "seconds": round(time.perf_counter() - start, 4),
                                 "primes": list(ideal.backend.primes[:2])}
    else:
        info["install_singular"] = INSTALL_HINT
    return info


def _text(info: dict) -> str:
    lines = [f"backends usable here: {', '.join(info['backends'])}",
             f"auto means: {info['auto']}",
             f"python-flint {info['python_flint']}, sympy {info['sympy']}"]
    if info["singular"]:
        check = info["modular_check"]
        lines.append(f"Singular: {info['singular']} (modular check "
                     f"{'passed' if check['ok'] else 'FAILED'} in {check['seconds']:.3f} s, primes "
                     f"{check['primes'][0]} and {check['primes'][1]})")
    else:
        lines.append(f"Singular: not found; decisions run over Q with flint (install: "
                     f"{info['install_singular']})")
    for name, path in info["other_engines"].items():
        lines.append(f"{name}: {path or 'not found'} (not used)")
    for name, path in info["report_tools"].items():
        lines.append(f"{name}: {path or 'not found'}")
    return "\n".join(lines)


def run_doctor(args) -> int:
    info = diagnose()
    emit(info, args.json, _text(info))
    check = info["modular_check"]
    return 0 if check is None or check["ok"] else 1

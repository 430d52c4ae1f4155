"""``cas-plugin paper``: Examples 1-4 and Tables 1-2 with the paper's values beside ours."""

from __future__ import annotations

from cas_plugin.cli import emit, non_negative_int


def register(sub, library):
    p = sub.add_parser("paper", help="reproduce the paper's Examples 1-4 and Tables 1-2")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the random points (default 0, as in the theorem base)")
    p.add_argument("--json", action="store_true", help="stable JSON on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    from cas_plugin.engine.paper import paper_results

    data = paper_results(seed=args.seed)
    emit(data, args.json, format_paper(data))
    return 0


def _table(title, rows, columns):
    out = [title, "  " + "example".ljust(11) + "".join(c.ljust(16) for c in columns)]
    for name, row in rows.items():
        cells = []
        for c in columns:
            mine, theirs = row["ours"].get(c), row["paper"].get(c)
            cells.append((f"{mine}" if mine == theirs else f"{mine} (paper {theirs})").ljust(16))
        out.append("  " + name.ljust(11) + "".join(cells))
        out += [f"    {k}: {v}" for k, v in row["differences"].items()]
    return out


def format_paper(d) -> str:
    ex = d["examples"]
    lines = ["Examples"]
    e1 = ex["Example 1"]
    lines.append(f"  1  A vs B: {e1['verdict']} at order {e1['order']}; uniform nu {e1['nu']}, "
                 f"generic nu {e1['nu_generic']}")
    for direction, c in e1["certificate"].items():
        lines.append(f"       {direction}: generic {{{', '.join(c['generic'])}}}, "
                     f"uniform {{{', '.join(c['uniform'])}}}")
    e2 = ex["Example 2"]
    lines.append(f"  2  A: {e2['verdict']} ({e2['solutions']} solution)")
    e3 = ex["Example 3"]
    lines.append(f"  3  C: {e3['verdict']}, family of dimension {e3['dimension']} "
                 f"(free: {', '.join(e3['free_parameters'])})")
    lines.append("       " + ", ".join(f"{k} {v}" for k, v in e3["quantities"].items()))
    lines.append("       parameters: " + ", ".join(f"{k} {v.split('_')[0]}"
                                                  for k, v in e3["parameters"].items()))
    red = e3["reduced"]
    lines.append(f"     C': {red['verdict']} with {red['solutions']} parameter solutions; "
                 f"face normal {red['face_normal']['verdict']}; symmetry "
                 + "; ".join(f"{s['map']} ({'proved' if s['proved'] else 'unproved'})"
                             for s in red["symmetries"]))
    e4 = ex["Example 4"]
    lines.append(f"  4  C' vs D: {e4['verdict']}, witness "
                 + ", ".join(f"{k}={v}" for k, v in (e4["witness"] or {}).items()))
    k = e4["with_eq28"]
    lines.append(f"       with eq. (28) ({k['given']}): {k['verdict']} at order {k['order']}, "
                 f"nu {k['nu']}")
    lines.append("")
    lines += _table("Table 1 (identifiability)", d["table1"],
                    ["beta", "nu_min", "nu_star_max", "nu_max", "nu"])
    lines.append("")
    lines += _table("Table 2 (distinguishability)", d["table2"], ["beta", "nu_min", "nu_max", "nu"])
    lines.append("")
    lines.append("Claims checked")
    r = d["checks"]["eq22_rank"]
    lines.append(f"  after eq. (22): the four first-order equations in p7-p10 have rank {r['rank']} "
                 f"(angle block rank {r['angle_block_rank']}); the paper says 4 -> "
                 f"{'holds' if r['holds'] else 'does not hold'}")
    c = d["checks"]["eq21_family"]
    lines.append(f"  eq. (21): under p3 = p3_hat, K3(p) - K3(p_hat) = {c['k3_difference_under_claim']}"
                 f" -> {'holds' if c['holds'] else 'does not hold'}; engine: p3 {c['engine_p3']}, "
                 f"p4 {c['engine_p4']}, face normal {c['engine_face_normal']}")
    return "\n".join(lines)

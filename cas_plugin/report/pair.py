"""The typesetting context of two models compared (:class:`ModelPair`)."""

from __future__ import annotations

from cas_plugin.report.builder import ViewBuilder, label_tex
from cas_plugin.report.notation import Notation, Terms, symbol_tex

__all__ = [
    "ModelPair",
]


class ModelPair:
    """Typesetting context of two models: B's parameters get a bar when names clash."""

    def __init__(self, b: ViewBuilder, model_a, model_b, result):
        self.a, self.b = model_a, model_b
        self.la, self.lb = b.listing(model_a, "a"), b.listing(model_b, "b")
        self.clash = sorted(set(model_a.parameters) & set(model_b.parameters))
        sensors = list(model_a.sensors) + [s for s in model_b.sensors if s not in model_a.sensors]
        angles = [s for s in sensors if s in model_a.angles or s in model_b.angles]
        n = Notation().sensors(sensors, angles).parameters(model_a.parameters)
        n.parameters([q for q in model_b.parameters if q not in self.clash])
        n.parameters(self.clash, accent="bar")
        self.notation = n
        self.same_sensors = tuple(model_a.sensors) == tuple(model_b.sensors)
        self.records = {r["label"]: r for r in result.equations}

    def b_name(self, q: str) -> str:
        return f"{q}__bar" if q in self.clash else q

    def b_tex(self, q: str) -> str:
        return symbol_tex(q, "bar") if q in self.clash else symbol_tex(q)

    def _from_ring(self, terms: Terms, tag: str) -> Terms:
        """Engine pair-ring names (``p1__a``, ``p1__b``) to display names."""
        out = {}
        for m, c in terms.items():
            names = []
            for n, e in m:
                base, _, t = n.rpartition("__")
                if t == tag and base:
                    n = self.b_name(base) if tag == "b" else base
                names.append((n, e))
            out[tuple(sorted(names))] = c
        return out

    def sides(self, label: str) -> tuple[Terms, Terms] | None:
        """Both sides of ``aI=bJ``: from the models' own series, else from the result records."""
        left, _, right = label.partition("=")
        if self.same_sensors:
            # "0" stands for an equation the model lacks (states with fewer contacts)
            ta = {} if left == "0" else self.la.terms_of(left)
            tb = {} if right == "0" else {tuple(sorted((self.b_name(n), e) for n, e in m)): c
                                          for m, c in self.lb.terms_of(right).items()}
            return ta, tb
        rec = self.records.get(label)
        if rec is None:
            return None
        return (self._from_ring(self._parse_ring(rec["a"]), "a"),
                self._from_ring(self._parse_ring(rec["b"]), "b"))

    def _parse_ring(self, text: str) -> Terms:
        n = Notation()
        n.kind.update({k: v for k, v in self.notation.kind.items() if v != "param"})
        for p in self.a.parameters:
            n.kind[p] = n.kind[f"{p}__a"] = "param"
        for q in self.b.parameters:
            n.kind[q] = n.kind[f"{q}__b"] = "param"
        return n.parse(text)

    def item_tex(self, label: str) -> str:
        """A prefix or certificate item as math: ``a5=b5``, ``H_b1``, ``given p3=q3``."""
        if label.startswith("given "):
            left, _, right = label[6:].partition("=")
            return f"{symbol_tex(left)} = {self.b_tex(right)}"
        if "=" in label:
            left, _, right = label.partition("=")
            return f"{label_tex(left)} = {label_tex(right)}"
        return label_tex(label)

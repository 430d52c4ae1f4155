"""The whitelist expression parser: what it accepts, what it rejects, and that it never executes.

Property tests (hypothesis) build random well-formed expression trees, print them
and check that they parse back to the expression built directly with SymPy; random
text and forbidden constructs must only ever raise ``ExpressionError``.
"""

from __future__ import annotations

import string
from fractions import Fraction

import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cas_plugin.errors import CasPluginError, ExpressionError, ModelError
from cas_plugin.model.expressions import MAX_DEPTH, MAX_EXPONENT, MAX_LENGTH, parse_expression

NAMES = ("p1", "p2", "x", "y", "theta", "alpha")
ANGLES = ("theta", "alpha")
SYMBOLS = {n: sympy.Symbol(n) for n in NAMES}
PROPERTY = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def parse(text, **kw):
    return parse_expression(text, SYMBOLS, ANGLES, path="model.yaml", field="equations[0]", **kw)


# ---------------------------------------------------------------- accepted grammar

@pytest.mark.parametrize("text, expected", [
    ("p1*cos(theta) + 1/2", SYMBOLS["p1"] * sympy.cos(SYMBOLS["theta"]) + sympy.Rational(1, 2)),
    ("x**2 - 2*x*y + y**2", (SYMBOLS["x"] - SYMBOLS["y"]) ** 2),
    ("-(p1 - p2)", SYMBOLS["p2"] - SYMBOLS["p1"]),
    ("+x", SYMBOLS["x"]),
    ("sin(theta)**2 + cos(alpha)", sympy.sin(SYMBOLS["theta"]) ** 2 + sympy.cos(SYMBOLS["alpha"])),
    ("cos((theta))", sympy.cos(SYMBOLS["theta"])),
    ("x**0", sympy.Integer(1)),
    (f"x**{MAX_EXPONENT}", SYMBOLS["x"] ** MAX_EXPONENT),
    ("sqrt(4)*x", 2 * SYMBOLS["x"]),
    ("sqrt(9/4)", sympy.Rational(3, 2)),
    ("x/4", SYMBOLS["x"] / 4),
    ("x/(1 + 1)", SYMBOLS["x"] / 2),
    ("  x  ", SYMBOLS["x"]),
    ("x  # trailing comment", SYMBOLS["x"]),
    ("1_000*x", 1000 * SYMBOLS["x"]),
])
def test_accepted_expressions(text, expected):
    assert sympy.expand(parse(text) - expected) == 0


@pytest.mark.parametrize("text, expected", [
    ("0.1", sympy.Rational(1, 10)),  # the decimal as written, not the binary float 0.1000000000000000055...
    ("2.5e2", sympy.Integer(250)),
    ("1e-3", sympy.Rational(1, 1000)),
    ("0.3333", sympy.Rational(3333, 10000)),
])
def test_decimals_are_exact_rationals(text, expected):
    value = parse(text)
    assert value == expected and value.is_Rational


def test_numbers_are_accepted_as_values():
    assert parse(3) == 3
    assert parse(0.25) == sympy.Rational(1, 4)


def test_definitions_act_as_symbols():
    k = SYMBOLS["p1"] * SYMBOLS["p2"]
    assert parse("K*x + 1", definitions={"K": k}) == k * SYMBOLS["x"] + 1


# ---------------------------------------------------------------- rejected input, with the message

@pytest.mark.parametrize("text, fragment", [
    ("q*x", "unknown symbol 'q'"),
    ("sin(x)", "not a declared angle"),
    ("sin(2*theta)", "not a declared angle"),
    ("sin(-theta)", "not a declared angle"),
    ("exp(theta)", "function exp is not allowed"),
    ("Sin(theta)", "function Sin is not allowed"),
    ("x**2.0", "float exponents are not allowed"),
    ("x**0.5", "float exponents are not allowed"),
    ("x**-1", "negative exponents"),
    ("x**y", "the exponent must be an integer literal"),
    ("x**True", "the exponent must be an integer literal"),
    (f"x**{MAX_EXPONENT + 1}", f"exponent larger than {MAX_EXPONENT}"),
    ("x**2**3", "the exponent must be an integer literal"),
    ("x/p1", "division by a non-constant expression"),
    ("1/(x - x)", "division by zero"),  # x - x is the number 0 once built
    ("1/0", "division by zero"),
    ("x/(1 - 1)", "division by zero"),
    ("sqrt(x)", "sqrt() takes a number"),
    ("sqrt(2)", "not a rational square"),
    ("sqrt(-4)", "sqrt() of a negative number"),
    ("sin(theta, alpha)", "takes exactly one positional argument"),
    ("cos(theta=1)", "takes exactly one positional argument"),
    ("sin", "function sin used without an argument"),
    ("x.real", "Attribute is not allowed"),
    ("lambda: x", "Lambda is not allowed"),
    ("[x]", "List is not allowed"),
    ("x[0]", "Subscript is not allowed"),
    ("x, y", "Tuple is not allowed"),
    ("x if y else p1", "IfExp is not allowed"),
    ("x == p1", "Compare is not allowed"),
    ("x and y", "BoolOp is not allowed"),
    ("(x := 1)", "NamedExpr is not allowed"),
    ("f'{x}'", "JoinedStr is not allowed"),
    ("'x'", "constant of type str is not allowed"),
    ("None", "constant of type NoneType is not allowed"),
    ("True", "constant of type bool is not allowed"),
    ("1j", "constant of type complex is not allowed"),
    ("...", "constant of type ellipsis is not allowed"),
    ("x ^ 2", "operator BitXor is not allowed"),
    ("x // 2", "operator FloorDiv is not allowed"),
    ("x % 2", "operator Mod is not allowed"),
    ("x @ y", "operator MatMult is not allowed"),
    ("~x", "operator Invert is not allowed"),
    ("not x", "operator Not is not allowed"),
    ("x +", "syntax error"),
    ("x\n+ 1", "syntax error"),
    ("", "empty expression"),
    ("   ", "empty expression"),
])
def test_rejected_expressions_name_path_field_and_text(text, fragment):
    with pytest.raises(ExpressionError) as info:
        parse(text)
    err = info.value
    message = str(err)
    assert fragment in message
    assert message.startswith("model.yaml: field equations[0]: ")
    assert err.path == "model.yaml" and err.field == "equations[0]"
    if text.strip():
        # the offending text (or the sub-expression that offends) is quoted
        assert err.value is not None and str(err.value) in text.strip()
        assert repr(err.value) in message


@pytest.mark.parametrize("value", [None, [], {}, True, b"x", object()])
def test_non_text_values_are_rejected(value):
    with pytest.raises(ExpressionError, match="must be a string or a number"):
        parse(value)


def test_unknown_symbol_hint_lists_declared_names():
    with pytest.raises(ExpressionError) as info:
        parse("p3*x")
    assert "declared: alpha, p1, p2, theta, x, y" in str(info.value)
    assert info.value.value == "p3"


def test_non_angle_hint_lists_declared_angles():
    with pytest.raises(ExpressionError) as info:
        parse("cos(y)")
    assert "declared angles: alpha, theta" in str(info.value)


def test_expression_errors_are_model_errors():
    with pytest.raises(ModelError):
        parse("exp(x)")
    assert issubclass(ExpressionError, ValueError) and issubclass(ExpressionError, CasPluginError)


def test_length_and_depth_limits():
    with pytest.raises(ExpressionError, match=f"longer than {MAX_LENGTH}"):
        parse("x+" * (MAX_LENGTH // 2) + "x")
    assert parse("(" * 150 + "x" + ")" * 150) == SYMBOLS["x"]  # parentheses are not nodes
    with pytest.raises(ExpressionError, match="syntax error"):  # Python's own limit is 200
        parse("(" * 250 + "x" + ")" * 250)
    deep = "-" * (MAX_DEPTH + 5) + "x"
    with pytest.raises(ExpressionError, match="nested deeper"):
        parse(deep)


@pytest.mark.parametrize("text", ["-" * 5000 + "x", "x+" * 5000 + "x"],
                         ids=["unary-5000", "sum-5000"])
def test_very_deep_nesting_is_an_expression_error(text):
    assert len(text) < MAX_LENGTH
    with pytest.raises(ExpressionError):
        parse(text)


def test_huge_decimal_exponent_is_rejected():
    # 1e30000 denotes a 30001-digit integer, more than MAX_LENGTH characters allow as an
    # integer literal; 1e99999999 (same grammar) never returns.  Checked fast with 1e30000.
    assert 30000 + 1 > MAX_LENGTH  # digits of 10**30000
    with pytest.raises(ExpressionError):
        parse("1e30000*x")


# ---------------------------------------------------------------- nothing is ever executed

PAYLOADS = [
    "__import__('os').system('touch {sentinel}')",
    "__import__('pathlib').Path('{sentinel}').touch()",
    "open('{sentinel}', 'w')",
    "exec(\"open('{sentinel}', 'w')\")",
    "eval(\"open('{sentinel}', 'w')\")",
    "(lambda: open('{sentinel}', 'w'))()",
    "[open('{sentinel}', 'w') for _ in (1,)]",
    "x.__class__.__mro__[1].__subclasses__()",
    "globals()['__builtins__']['open']('{sentinel}', 'w')",
    "sin.__globals__",
    "breakpoint()",
]


@pytest.mark.parametrize("payload", PAYLOADS)
def test_code_is_rejected_and_never_runs(payload, tmp_path):
    sentinel = tmp_path / "pwned"
    text = payload.format(sentinel=sentinel)
    for wrapped in (text, f"x + {text}", f"({text})*2", f"sin(theta)*{text}"):
        with pytest.raises(ExpressionError):
            parse(wrapped)
    assert not sentinel.exists()


def test_model_file_with_import_is_rejected_and_runs_nothing(tmp_path):
    from cas_plugin.model.contact_model import load_model

    sentinel = tmp_path / "pwned"
    path = tmp_path / "evil.yaml"
    path.write_text("name: evil\nsensors: [x]\nparameters: [p1]\nequations:\n"
                    f"  - \"p1*x + __import__('os').system('touch {sentinel}')\"\n",
                    encoding="utf-8")
    with pytest.raises(ExpressionError) as info:
        load_model(path)
    assert str(path) in str(info.value) and "equations[0]" in str(info.value)
    assert "__import__('os').system" in str(info.value)
    assert not sentinel.exists()


# ---------------------------------------------------------------- properties

LEAVES = st.one_of(
    st.integers(0, 60).map(lambda n: ("int", n)),
    st.sampled_from(["0.5", "2.25", "1e-2", "0.125"]).map(lambda t: ("dec", t)),
    st.sampled_from(NAMES).map(lambda n: ("sym", n)),
    st.tuples(st.sampled_from(["sin", "cos"]), st.sampled_from(ANGLES)).map(
        lambda fa: ("trig",) + fa),
    st.sampled_from([1, 4, 9, 49]).map(lambda n: ("sqrt", n)),
)


def _extend(children):
    return st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*"]), children, children).map(
            lambda t: ("bin",) + t),
        st.tuples(children, st.integers(1, 12)).map(lambda t: ("div",) + t),
        st.tuples(children, st.integers(0, 3)).map(lambda t: ("pow",) + t),
        children.map(lambda c: ("neg", c)),
    )


TREES = st.recursive(LEAVES, _extend, max_leaves=12)


def render(tree) -> str:
    """Text of an expression tree, fully parenthesised."""
    kind = tree[0]
    if kind in ("int", "dec"):
        return str(tree[1])
    if kind == "sym":
        return tree[1]
    if kind == "trig":
        return f"{tree[1]}({tree[2]})"
    if kind == "sqrt":
        return f"sqrt({tree[1]})"
    if kind == "bin":
        return f"({render(tree[2])} {tree[1]} {render(tree[3])})"
    if kind == "div":
        return f"({render(tree[1])})/{tree[2]}"
    if kind == "pow":
        return f"({render(tree[1])})**{tree[2]}"
    return f"-({render(tree[1])})"


def build(tree) -> sympy.Expr:
    """The same tree built directly with SymPy operations (the reference)."""
    kind = tree[0]
    if kind == "int":
        return sympy.Integer(tree[1])
    if kind == "dec":
        frac = Fraction(tree[1])
        return sympy.Rational(frac.numerator, frac.denominator)
    if kind == "sym":
        return SYMBOLS[tree[1]]
    if kind == "trig":
        return getattr(sympy, tree[1])(SYMBOLS[tree[2]])
    if kind == "sqrt":
        return sympy.sqrt(tree[1])
    if kind == "bin":
        a, b = build(tree[2]), build(tree[3])
        return {"+": a + b, "-": a - b, "*": a * b}[tree[1]]
    if kind == "div":
        return build(tree[1]) / tree[2]
    if kind == "pow":
        return build(tree[1]) ** tree[2]
    return -build(tree[1])


@PROPERTY
@given(TREES)
def test_random_trees_print_and_reparse(tree):
    assert sympy.expand(parse(render(tree)) - build(tree)) == 0


@PROPERTY
@given(TREES)
def test_sympy_printing_reparses_to_the_same_expression(tree):
    # model files are written back with str(expr) (dump_model): that text must parse again
    expr = build(tree)
    assert sympy.expand(parse(str(expr)) - expr) == 0


TOKENS = ["x", "y", "p1", "theta", "sin", "cos", "sqrt", "exp", "__import__", "os", "(", ")",
          "+", "-", "*", "/", "**", "2", "0.5", "-1", ".", ",", "'os'", "lambda", ":", "[", "]",
          "=", "==", "1e5", " ", "system", "_", "j", "if", "else", "not", "@", "%"]


# ast.parse warns about text such as "1x" (invalid decimal literal) before failing on it
@pytest.mark.filterwarnings("ignore::SyntaxWarning")
@PROPERTY
@given(st.one_of(st.text(max_size=40),
                 st.text(alphabet=string.printable, max_size=40),
                 st.lists(st.sampled_from(TOKENS), max_size=14).map("".join)))
def test_arbitrary_text_parses_or_raises_expression_error(text):
    try:
        expr = parse(text)
    except ExpressionError as err:
        assert err.path == "model.yaml" and err.field == "equations[0]"
        return
    assert isinstance(expr, sympy.Expr)
    assert expr.free_symbols <= set(SYMBOLS.values())
    for f in expr.atoms(sympy.Function):
        assert f.func in (sympy.sin, sympy.cos) and f.args[0].name in ANGLES


FORBIDDEN = st.sampled_from([
    "__import__('os')", "exp(x)", "sin(x)", "x**0.5", "x**-2", "x/y", "sqrt(x)", "x.real",
    "(lambda: 1)()", "'s'", "q", "x[0]", "abs(x)", "x if x else y", "[x]", "pi", "E", "I",
])


@PROPERTY
@given(TREES, FORBIDDEN, st.sampled_from(["{t} + {f}", "({f})*{t}", "{t} - ({f})**2",
                                          "({t})/2 + {f}", "sin(theta)*{f}"]))
def test_a_forbidden_piece_anywhere_is_rejected(tree, forbidden, template):
    with pytest.raises(ExpressionError):
        parse(template.format(t=render(tree), f=forbidden))

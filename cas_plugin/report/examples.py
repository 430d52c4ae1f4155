"""Small contact models for the examples in the docstrings of the report modules.

Each docstring example of a view block or a sentence builds its models from
this one table instead of writing the same model mapping again.
"""

from __future__ import annotations

__all__ = [
    "EXAMPLE_MODELS",
    "example_model",
]

EXAMPLE_MODELS = {
    "sq": {"name": "sq", "sensors": ["x"], "parameters": ["a"], "equations": ["a**2*x - 1"]},
    "plane": {"name": "line", "sensors": ["x", "y"], "parameters": ["a", "b"],
              "equations": ["a*x + b*y - 1"]},
    "line": {"name": "line", "sensors": ["x", "y"], "parameters": ["a"], "equations": ["a*x - y"]},
    "slope-p": {"name": "a", "sensors": ["x", "y"], "parameters": ["p"], "equations": ["y - p*x"]},
    "slope-q": {"name": "c", "sensors": ["x", "y"], "parameters": ["q"],
                "equations": ["2*y - 2*q*x"]},
    "point": {"name": "a", "sensors": ["x"], "parameters": ["p"], "equations": ["x - p"]},
    "parabola": {"name": "b", "sensors": ["x"], "parameters": ["q"], "equations": ["x**2 - q"]},
}


def example_model(key: str):
    """The contact model of ``EXAMPLE_MODELS[key]``, built by
    :func:`~cas_plugin.model.contact_model.model_from_mapping`.

    Examples
    --------
    >>> m = example_model("sq")
    >>> m.name, m.sensors, m.parameters
    ('sq', ('x',), ('a',))
    """
    from cas_plugin.model.contact_model import model_from_mapping

    return model_from_mapping(EXAMPLE_MODELS[key])

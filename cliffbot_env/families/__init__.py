"""Named scenario families: randomised YAML scenarios shipped inside the package.

``train`` is the distribution policies may train on; every other family is a test family that
differs from it in the ways its YAML header says (docs/families.md). The files are package data,
read through :mod:`importlib.resources`, so they load from an installed wheel as from a
checkout::

    >>> from cliffbot_env.families import family, names
    >>> "train" in names() and family("train").randomize is not None
    True

``python -m cliffbot_env.families`` prints every family's randomisation ranges beside train's.
"""

from __future__ import annotations

from importlib import resources

from cliffbot_env.scenario import Scenario, ScenarioError, _suggest, scenario_from_dict

TRAIN = "train"


def names() -> list[str]:
    """The shipped families, ``train`` first, then the test families by name."""
    found = sorted(
        p.name.removesuffix(".yaml")
        for p in resources.files(__name__).iterdir()
        if p.name.endswith(".yaml")
    )
    return [TRAIN] + [n for n in found if n != TRAIN]


def test_families() -> list[str]:
    """Every family but ``train``."""
    return [n for n in names() if n != TRAIN]


def family(name: str) -> Scenario:
    """The randomised scenario of a shipped family."""
    import yaml

    if name not in names():
        raise ScenarioError(f"unknown family {name!r}{_suggest(name, names())}")
    text = resources.files(__name__).joinpath(f"{name}.yaml").read_text(encoding="utf-8")
    try:
        return scenario_from_dict(yaml.safe_load(text))
    except ScenarioError as e:
        raise ScenarioError(f"family {name}: {e}") from None

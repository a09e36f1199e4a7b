"""Every probe's words about what its ray meets are true: a student reasons from them.

A check's message says where it went wrong in a probe's words ("for a camera ray onto the demo's
yellow ground: expected ..., got ..."), so a ray said to go onto a sphere must meet that sphere
first, and one said to meet nothing must meet nothing.  The words are read as a student reads
them, for every probe of every chapter whose arguments are a ray (``O, D, t_min, t_max``); the
first hit is found here with the quadratic written out, not with the listings the checker uses.
"""

import math
import re

import pytest

from .test_every_chapter import CHAPTERS, chapter

#: The colours the probes' words name, by their RGB.
COLOURS = {"red": (255, 0, 0), "green": (0, 255, 0), "blue": (0, 0, 255), "yellow": (255, 255, 0),
           "white": (255, 255, 255)}  # fmt: skip
#: Words that say the ray meets nothing.
MISSES = re.compile(r"meets nothing|meets none|misses|into the demo's white sky")


def _first_hit(O, D, t_min, t_max, spheres):
    """The sphere ``O + t D`` meets first with ``t_min < t < t_max``, or None."""
    best, hit = math.inf, None
    for sphere in spheres:
        CO = [o - c for o, c in zip(O, sphere.center)]
        a = sum(d * d for d in D)
        b = 2 * sum(co * d for co, d in zip(CO, D))
        c = sum(co * co for co in CO) - sphere.radius**2
        disc = b * b - 4 * a * c
        if disc < 0:
            continue
        for t in ((-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)):
            if t_min < t < t_max and t < best:
                best, hit = t, sphere
    return hit


def _ray_cases():
    """``(chapter, function, probe, case)`` of every probe case whose first four arguments are a ray."""
    found = []
    for name in CHAPTERS:
        ch = chapter(name)
        for function, probe in ch.probes.names():
            parameters = ch.contract.contract.function(function).parameters
            if parameters[:4] != ("O", "D", "t_min", "t_max"):
                continue
            found += [(name, function, probe, case) for case in ch.probes.cases(function, probe)]
    return found


CASES = _ray_cases()


def _said(where: str) -> str | None:
    """What the words say the ray meets: "nothing", or the words after "onto"; None where they say neither."""
    if MISSES.search(where):
        return "nothing"
    match = re.search(r"\bonto (?:the |a |an )?(.*)", where)
    return match.group(1) if match else None


def test_the_probes_that_talk_about_their_ray_are_many():
    said = [c for *_, c in CASES if _said(c.where)]
    assert len(said) >= 25, len(said)  # every chapter's trace_ray probes describe their rays


@pytest.mark.parametrize(("name", "function", "probe", "case"), [c for c in CASES if _said(c[3].where)],
                         ids=lambda v: v if isinstance(v, str) else None)  # fmt: skip
def test_a_ray_meets_first_what_its_probe_says_it_meets(name, function, probe, case):
    O, D, t_min, t_max = case.args[:4]
    hit = _first_hit(O, D, t_min, t_max, case.scene.spheres)
    said = _said(case.where)
    if said == "nothing":
        assert hit is None, f"{case.where}: it meets the sphere at {hit.center}"
        return
    assert hit is not None, f"{case.where}: it meets nothing"
    colour = re.search(r"\b(" + "|".join(COLOURS) + r")\b", said)
    if colour:
        assert tuple(round(c) for c in hit.color) == COLOURS[colour.group(1)], f"{case.where}: it meets {hit}"
    given = re.search(r"colour \((\d+), (\d+), (\d+)\)", said)
    if given:
        assert tuple(round(c) for c in hit.color) == tuple(map(int, given.groups())), f"{case.where}: {hit}"
    radius = re.search(r"radius[- ](\d+(?:\.\d+)?)", said)
    if radius:
        assert hit.radius == float(radius.group(1)), f"{case.where}: it meets {hit}"
    if re.search(r"\bground\b", said):
        assert hit.radius == max(s.radius for s in case.scene.spheres), f"{case.where}: it meets {hit}"


#: What the shadow probes' words say of a light: (words, the kind of light, whether it is blocked).
SHADOW_WORDS = [
    (r"between it and the point light", "PointLight", True),
    (r"on the far side of the point light", "PointLight", False),
    (r"directional light blocked", "DirectionalLight", True),
    (r"the point light is blocked", "PointLight", True),
    (r"directional lights after it are not", "DirectionalLight", False),
]


def _lighting_cases():
    """``(chapter, function, probe, case)`` of every probe case whose arguments are a surface point (P, N, V, ...)."""
    found = []
    for name in CHAPTERS:
        ch = chapter(name)
        for function, probe in ch.probes.names():
            if ch.contract.contract.function(function).parameters[:3] == ("P", "N", "V"):
                found += [(name, function, probe, case) for case in ch.probes.cases(function, probe)]
    return found


SHADOWED = [c for c in _lighting_cases() if any(re.search(w, c[3].where) for w, _, _ in SHADOW_WORDS)]


def test_the_shadow_probes_say_which_light_is_blocked():
    assert len(SHADOWED) >= 4, [c[3].where for c in SHADOWED]


@pytest.mark.parametrize(("name", "function", "probe", "case"), SHADOWED,
                         ids=lambda v: v if isinstance(v, str) else None)  # fmt: skip
def test_a_light_is_blocked_from_its_point_exactly_when_its_probe_says_so(name, function, probe, case):
    from cgfs.teaching.material.probes import PROBE_OPTIONS

    P = case.args[0]
    epsilon = (case.options or PROBE_OPTIONS).shadow_epsilon
    for words, kind, blocked in SHADOW_WORDS:
        if not re.search(words, case.where):
            continue
        lights = [light for light in case.scene.lights if type(light).__name__ == kind]
        assert lights, f"{case.where}: no {kind}"
        for light in lights:
            if kind == "PointLight":
                L, t_max = [q - p for q, p in zip(light.position, P)], 1.0
            else:
                L, t_max = light.direction, math.inf
            found = _first_hit(P, L, epsilon, t_max, case.scene.spheres) is not None
            assert found == blocked, f"{case.where}: the {kind} is {'' if found else 'not '}blocked"

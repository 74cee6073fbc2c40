"""Checks on a chapter's MyST source that the chapter test files share."""

import re


def assert_course_structure(text: str) -> None:
    """A learning-objectives box linking the notation page, a Summary, at least three exercises
    each with one solution hidden in a dropdown, and no "Try it" list left."""
    assert "```{admonition} Learning objectives" in text
    assert "</book/notation>" in text or "{doc}`/book/notation`" in text
    assert re.search(r"^## Summary$", text, flags=re.M)
    exercises = re.findall(r"^:::\{exercise\}\n:label: (\S+)", text, flags=re.M)
    assert len(exercises) >= 3
    solutions = re.findall(r"^:::\{solution(?:-start)?\} (\S+)\n:class: dropdown", text, flags=re.M)
    assert sorted(solutions) == sorted(exercises), "every exercise has one hidden solution"
    assert text.count(":::{solution-start}") == text.count(":::{solution-end}")
    assert "## Try it" not in text

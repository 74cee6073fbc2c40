"""Helpers the lab graders share: student-facing comparisons and a scripted generator."""

from __future__ import annotations

import numpy as np


def _array(x, what: str) -> np.ndarray:
    if hasattr(x, "detach"):                        # a torch tensor
        x = x.detach().cpu().double().numpy()
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise AssertionError(f"{what}: expected numbers, got {type(x).__name__} {str(x)[:80]}") from None


def close(got, want, what: str, rtol: float = 1e-9, atol: float = 1e-12) -> None:
    """Assert ``got`` equals ``want`` (same shape, within tolerance), naming ``what`` for the student."""
    got_a, want_a = _array(got, what), _array(want, what)
    assert got_a.shape == want_a.shape, f"{what}: expected shape {want_a.shape}, got {got_a.shape}"
    if not np.allclose(got_a, want_a, rtol=rtol, atol=atol, equal_nan=True):
        k = np.unravel_index(np.argmax(np.abs(got_a - want_a)), got_a.shape) if got_a.shape else ()
        where = f" at index {tuple(int(i) for i in k)}" if k else ""
        raise AssertionError(f"{what}: expected {float(want_a[k]):.10g}{where}, got {float(got_a[k]):.10g}")


def same_draws(rng_after, rng_expected, what: str) -> None:
    """Assert two generators are in the same state (the draw contract was followed)."""
    assert rng_after.bit_generator.state == rng_expected.bit_generator.state, (
        f"{what}: your function drew a different number of random values than the docstring's "
        "draw contract says (compare the generator calls, their order and their sizes)")


class DrawContractError(AssertionError):
    """A scripted generator was asked for a draw its script does not hold: the submission's
    generator calls differ from the docstring's draw contract."""


class ScriptedRng:
    """A stand-in for ``numpy.random.Generator`` whose draws are scripted, to reach boundary
    cases a real generator almost never produces (``random() == 0.0``, exactly ``epsilon``).

    A call the script has no value for -- another method, or one call too many -- raises
    :class:`DrawContractError` naming the calls made, so the student reads "the draw contract"
    rather than an ``IndexError`` from inside the grader."""

    def __init__(self, random=(), integers=(), choice=None):
        self._random, self._integers, self._choice = list(random), list(integers), choice
        self.calls = []

    def _refuse(self, call: str, expected: str):
        made = ", ".join(self.calls[:-1]) or "none"
        raise DrawContractError(
            f"your code called rng.{call} where the docstring's draw contract expects {expected} "
            f"(generator calls before it: {made}); follow the draw contract exactly -- which calls, in which order")

    def random(self, size=None):
        self.calls.append("random")
        n = 1 if size is None else int(np.prod(size))
        if len(self._random) < n:
            self._refuse(f"random({'' if size is None else size})", "no further rng.random() draw here")
        if size is None:
            return float(self._random.pop(0))
        vals, self._random = self._random[:n], self._random[n:]
        return np.array(vals, dtype=np.float64).reshape(size)

    def integers(self, low, high=None, size=None):
        self.calls.append("integers")
        if not self._integers:
            self._refuse(f"integers({low})", "no rng.integers draw here")
        return self._integers.pop(0)

    def choice(self, a, *args, **kwargs):
        self.calls.append("choice")
        if self._choice is None and np.ndim(a) == 0:
            self._refuse(f"choice({a})", f"rng.integers({a}) for a uniformly random action (rng.choice is only for "
                         "choosing among tied actions, from the array of their indices)")
        return self._choice(a) if self._choice else np.asarray(a)[0]

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        self.calls.append(name)
        self._refuse(f"{name}(...)", "only the draws the docstring lists")


def raises(exc_type, fn, what: str) -> None:
    """Assert ``fn()`` raises ``exc_type`` (a NotImplementedError passes through unchanged)."""
    try:
        fn()
    except exc_type:
        return
    except NotImplementedError:
        raise
    except Exception as e:
        raise AssertionError(f"{what}: expected {exc_type.__name__}, got {type(e).__name__}: {e}") from None
    raise AssertionError(f"{what}: expected {exc_type.__name__}, but nothing was raised")

"""Locating a critical parameter: where the Hessian's eigenvalue nearest zero crosses zero.

Between a stable state (lo) and an unstable one (hi) the eigenvalue mu that changes sign is
close to linear in the parameter, so regula falsi on mu finds its root in one or two
evaluations where bisection needs ten. Each point is the secant root nudged by 0.45 of the
tolerance towards the side that moved least recently, so two accurate secant steps close the
bracket from both sides; when one side moves twice in a row, the other side's eigenvalue is
halved (the Illinois method), so a curved eigenvalue does not make the secant crawl. Without
eigenvalues, or when the secant root is not inside the bracket, or when one side has moved
three times in a row, the point is the midpoint: the bracket always shrinks, as fast as
bisection at worst. The bracket is the inertia's (stable or not), never the eigenvalue's, so an
eigenvalue that is off cannot misplace it.
"""

from __future__ import annotations

NUDGE = 0.45  # fraction of the tolerance a secant point is moved past the secant root
MAX_SAME_SIDE = 3  # after this many moves of one side in a row, bisect


class CriticalBracket:
    """[lo, hi] with lo stable and hi unstable, shrunk to width <= rtol |hi|.

    mu_lo > 0 and mu_hi < 0 are the eigenvalues nearest zero at the ends (None if unknown).
    Call next_point(), evaluate the state there, then update(point, stable, mu)."""

    def __init__(self, lo: float, hi: float, rtol: float, mu_lo: float | None = None, mu_hi: float | None = None):
        if not lo < hi:
            raise ValueError(f"a bracket needs lo < hi, got [{lo}, {hi}]")
        self.lo, self.hi, self.rtol = float(lo), float(hi), float(rtol)
        self.mu_lo, self.mu_hi = mu_lo, mu_hi
        self._last = None  # 'lo' or 'hi': the side that moved last
        self._same = 0
        self.evaluations = 0

    @property
    def tol(self) -> float:
        """The bracket width at which it is done: rtol |hi| (parameter units)."""
        return self.rtol * abs(self.hi)

    def done(self) -> bool:
        """Whether the bracket is located.

        Returns:
            True once hi - lo <= tol.
        """
        return self.hi - self.lo <= self.tol

    def _secant(self) -> float | None:
        mu_lo, mu_hi = self.mu_lo, self.mu_hi
        if mu_lo is None or mu_hi is None or not (mu_lo > 0 > mu_hi) or self._same >= MAX_SAME_SIDE:
            return None
        root = self.lo + mu_lo * (self.hi - self.lo) / (mu_lo - mu_hi)
        root += NUDGE * self.rtol * abs(root) * (-1.0 if self._last == "hi" else 1.0)
        margin = 0.01 * self.rtol * abs(root)
        return root if self.lo + margin < root < self.hi - margin else None

    def next_point(self) -> float:
        """The parameter to evaluate next.

        Returns:
            The nudged secant root of mu inside the bracket, else the midpoint.
        """
        point = self._secant()
        return 0.5 * (self.lo + self.hi) if point is None else point

    def update(self, point: float, stable: bool, mu: float | None = None) -> None:
        """Shrink the bracket by the state evaluated at a point.

        Args:
            point: the parameter evaluated (from next_point).
            stable: whether the state there has no negative direction.
            mu: the eigenvalue nearest zero there (None if unknown; kept only if of the right
                sign: > 0 when stable, < 0 when not).
        """
        self.evaluations += 1
        side = "lo" if stable else "hi"
        if stable:
            self.lo, self.mu_lo = point, (mu if mu is not None and mu > 0 else None)
        else:
            self.hi, self.mu_hi = point, (mu if mu is not None and mu < 0 else None)
        if side == self._last:  # Illinois: the stale end's eigenvalue counts half, or regula falsi crawls
            if stable and self.mu_hi is not None:
                self.mu_hi *= 0.5
            elif not stable and self.mu_lo is not None:
                self.mu_lo *= 0.5
        self._same = self._same + 1 if side == self._last else 1
        self._last = side

"""Two classical procedural animations: the clock and the bouncing ball.

Both are built from :func:`~animkit.channels.expression` channels, so their parameters can
be numbers or channels, they are evaluated over all frames at once, and they have exact
derivatives.
"""

from __future__ import annotations

from typing import NamedTuple

from animkit.channels.expression import Expression, expression
from animkit.channels.protocol import ChannelLike

__all__ = ["ClockHands", "bouncing_ball", "clock"]

#: Seconds for one turn of the second, minute and hour hands.
SECOND_TURN = 60.0
MINUTE_TURN = 3600.0
HOUR_TURN = 43200.0


class ClockHands(NamedTuple):
    """The three hands of a clock, each a scalar channel of angles (radians).

    Angles are measured clockwise from 12 o'clock: a hand at angle ``a`` points along
    ``(sin a, cos a)`` in the clock face's plane (x to the right, y up); as a rotation about
    the axis pointing out of the face towards the viewer it is ``-a``. The angles grow
    without wrapping (one turn adds 2 pi), so the channels stay continuous.
    """

    hour: Expression
    minute: Expression
    second: Expression


def clock(seconds: ChannelLike | None = None) -> ClockHands:
    """The hands of a clock, all driven by one ``seconds`` parameter so they always agree.

    Args:
        seconds: the time the clock shows, in seconds after 12:00:00: a number (a still
            clock) or a scalar channel (e.g. ``expression("t + 36000")`` for a clock
            started at 10:00, or a curve that runs it fast or backwards). By default the
            clock shows the animation time ``t`` itself.

    Returns:
        :class:`ClockHands` ``(hour, minute, second)``: angles clockwise from 12 o'clock,
        radians, ``2 pi seconds / 43200``, ``2 pi seconds / 3600`` and ``2 pi seconds / 60``.
        Hence ``minute = 12 hour`` and ``second = 60 minute`` (mod 2 pi, and exactly up to
        rounding, as the angles do not wrap).
    """
    s: ChannelLike = expression("t", name="clock.seconds") if seconds is None else seconds
    hands = [
        expression(f"tau * seconds / {turn:g}", {"seconds": s}, name=f"clock.{which}")
        for which, turn in (("hour", HOUR_TURN), ("minute", MINUTE_TURN), ("second", SECOND_TURN))
    ]
    return ClockHands(*hands)


def bouncing_ball(
    omega: ChannelLike,
    theta0: ChannelLike = 0.0,
    k: ChannelLike = 0.0,
    height: ChannelLike = 1.0,
) -> Expression:
    """The height of a bouncing ball: ``height * abs(sin(omega*t + theta0)) * exp(-k*t)``.

    A damped bounce: ``|sin|`` makes the arches (contact where
    ``omega t + theta0`` is a multiple of pi, every ``pi / omega`` seconds) and ``e^(-k t)``
    makes each arch lower than the one before.

    Args:
        omega: angular frequency, radians per second (a bounce every pi/omega seconds).
        theta0: phase at t = 0, radians.
        k: decay rate, per second (0: no loss).
        height: height of the first arch (length units).

    Each may be a number or a scalar channel. Returns a scalar :class:`Expression`
    channel (length units) with exact derivatives; its ``params`` hold the four values.
    """
    return expression(
        "height * abs(sin(omega*t + theta0)) * exp(-k*t)",
        {"omega": omega, "theta0": theta0, "k": k, "height": height},
        name="bouncing_ball",
    )

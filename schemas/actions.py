"""The six discrete navigation actions and the per-action judgements of the protocol."""

from __future__ import annotations

from enum import StrEnum


class Action(StrEnum):
    """A navigation primitive. The value is the canonical text used in every file and conversation."""

    MOVE_FORWARD = "Move forward"
    MOVE_FORWARD_LEFT = "Move forward-left"
    MOVE_FORWARD_RIGHT = "Move forward-right"
    TURN_LEFT = "Turn left"
    TURN_RIGHT = "Turn right"
    STOP = "Stop"

    @property
    def id(self) -> int:
        """Stable integer id (0–5), also the ClassLabel index in exports."""
        return _ACTION_IDS[self]

    @property
    def tier(self) -> int:
        """Efficiency tier: 0 forward, 1 forward-left/right, 2 turns, 3 stop (lower is better)."""
        return _TIERS[self]

    @classmethod
    def from_id(cls, action_id: int) -> Action:
        return ACTIONS[action_id]

    def __str__(self) -> str:
        return self.value


ACTIONS: tuple[Action, ...] = tuple(Action)
ACTION_NAMES: tuple[str, ...] = tuple(a.value for a in ACTIONS)
_ACTION_IDS = {a: i for i, a in enumerate(ACTIONS)}
_TIERS = {
    Action.MOVE_FORWARD: 0,
    Action.MOVE_FORWARD_LEFT: 1,
    Action.MOVE_FORWARD_RIGHT: 1,
    Action.TURN_LEFT: 2,
    Action.TURN_RIGHT: 2,
    Action.STOP: 3,
}


class Judgement(StrEnum):
    """An annotator's verdict on one action (protocol steps 1 and 2)."""

    EXCLUDED = "excluded"  # infeasible (collision, non-drivable ground); for Stop: not needed
    UNCOMFORTABLE = "uncomfortable"  # feasible but socially worse (too close to people)
    COMFORTABLE = "comfortable"  # feasible and keeps a comfortable distance


class TrafficSide(StrEnum):
    """Which side the local walking convention keeps to; decides the default tie order."""

    KEEP_RIGHT = "keep_right"
    KEEP_LEFT = "keep_left"


def default_tie_order(traffic_side: TrafficSide | str) -> tuple[Action, ...]:
    """Full action order used as the last sort key: efficiency tiers, the kept side first."""
    side = TrafficSide(traffic_side)
    if side is TrafficSide.KEEP_RIGHT:
        return (
            Action.MOVE_FORWARD,
            Action.MOVE_FORWARD_RIGHT,
            Action.MOVE_FORWARD_LEFT,
            Action.TURN_RIGHT,
            Action.TURN_LEFT,
            Action.STOP,
        )
    return (
        Action.MOVE_FORWARD,
        Action.MOVE_FORWARD_LEFT,
        Action.MOVE_FORWARD_RIGHT,
        Action.TURN_LEFT,
        Action.TURN_RIGHT,
        Action.STOP,
    )

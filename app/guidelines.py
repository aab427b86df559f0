"""The annotation protocol as shown next to the form (fixed text of the app, never user input)."""

from __future__ import annotations

from schemas import TrafficSide

_GUIDELINES = """\
**Answer the three questions** for the robot's camera view: describe the scene, predict how the pedestrians
will move, then judge every action.

**Judge each of the six actions** — the ranking follows from your judgements:

1. **Feasibility** — *excluded*: the action collides with a person or an obstacle, or leaves drivable ground.
   For **Stop**: *excluded* means stopping is not needed; judge it *uncomfortable* or *comfortable* only
   when the robot must stop, or as the fallback when nothing else is feasible.
2. **Social norms** — *uncomfortable*: feasible, but passes people closer than a comfortable distance, cuts
   across their path or makes them yield. *comfortable*: feasible and keeps a comfortable distance.
3. **Efficiency** — among equally comfortable actions: forward › forward-left / forward-right › turns › stop.

Ties inside a tier (forward-left vs forward-right, turn left vs turn right) follow the project's traffic side
({side}); flip them with the tie-break controls when the scene favours the other side.

**Override** the derived order only when the protocol gets this scene wrong, and say why: the deviation is
recorded and reported.

**Scene attributes**: *route options* = distinct traversable routes you can see (at least 1); *influential
pedestrians* = people who change which action is best. Check the prefilled values.

**Unsure?** Tick *unsure* and leave a comment. **Bad image?** Skip it with a reason.
"""


def guidelines_markdown(traffic_side: TrafficSide | str) -> str:
    side = TrafficSide(traffic_side)
    text = "keep right: right before left" if side is TrafficSide.KEEP_RIGHT else "keep left: left before right"
    return _GUIDELINES.format(side=text)

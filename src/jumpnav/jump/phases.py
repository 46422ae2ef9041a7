"""The four phases of a jump (paper section III-B) and their contact sets.

1. all feet: both planar feet on the floor; the robot pitches up on its back feet;
2. rear feet: only the back foot on the floor (with the contact relaxation delta);
3. flight: no contact, ballistic base, free legs;
4. landing: both feet on the floor from touchdown to the final stand.

Touchdown (3 -> 4): the flight ends with both feet on the floor. With
``JumpOptions.touchdown == "impact"`` (the default) an inelastic impact map turns the flight's
last qd into the landing's first (``impact_map`` block, normal impulse bounded); with "soft"
the feet arrive at zero velocity and q, qd are continuous across the boundary. Every other
phase boundary is continuous in q and qd.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Phase:
    """One jump phase: number (1-4), name, feet in contact, and whether it is a take-off phase
    (1, 2: the feet push the robot off the floor)."""

    number: int
    name: str
    contacts: tuple[str, ...]
    takeoff: bool

    def in_contact(self, foot: str) -> bool:
        return foot in self.contacts


PHASES = (
    Phase(1, "all_feet", ("front", "back"), takeoff=True),
    Phase(2, "rear_feet", ("back",), takeoff=True),
    Phase(3, "flight", (), takeoff=False),
    Phase(4, "landing", ("front", "back"), takeoff=False),
)
"""The four phases, in order."""
FEET = ("front", "back")

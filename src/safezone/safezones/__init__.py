"""Safe zones (MODEL.md §4): the region an object may sweep in one step, or over a horizon."""

from safezone.safezones.builder import SafeZoneBuilder, ZoneSet
from safezone.safezones.sector import sector_pieces

__all__ = ["SafeZoneBuilder", "ZoneSet", "sector_pieces"]

"""granstat's PeGS2 source (``source="pegs2"``): photoelastic contact forces of 2D disc packs."""

"""The Earth: its magnetic field (the World Magnetic Model) and map geodesy (bearings)."""

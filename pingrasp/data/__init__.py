"""Data files shipped with pingrasp (the demo grasp)."""

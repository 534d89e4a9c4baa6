"""Example auvctl controllers (see docs/controllers.md)."""

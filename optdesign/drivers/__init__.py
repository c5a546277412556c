"""Drivers: each takes a Problem (compiled once) and returns a Result object."""

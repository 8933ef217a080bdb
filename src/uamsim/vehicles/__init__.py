"""Vehicles as data: TOML files (masses, wing, rotor groups, motors, battery) and their loader."""

from uamsim.vehicles.loader import load_vehicle
from uamsim.vehicles.model import Battery, Motor, RotorGroup, Vehicle, Wing

__all__ = ["Battery", "Motor", "RotorGroup", "Vehicle", "Wing", "load_vehicle"]

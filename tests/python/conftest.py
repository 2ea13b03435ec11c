"""Shared fixtures of the Python tests: the shipped mega6 and its chain."""

import pathlib

import pytest

import armkit

SOURCE = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def robot():
    return armkit.load_robot("mega6")


@pytest.fixture()
def chain(robot):
    return robot.chain()

"""Argument types for the ``tipover`` commands: a bad value is named before anything starts."""

from __future__ import annotations

import argparse
import math


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(text)


def namespace(text: str) -> str:
    """A ROS namespace, absolute (``loader2`` gives ``/loader2``; ``/`` is the root)."""
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace

    name = text if text.startswith("/") else f"/{text}"
    try:
        validate_namespace(name)
    except InvalidNamespaceException as err:
        raise argparse.ArgumentTypeError(f"not a ROS namespace: {text!r} ({err})") from None
    return name


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value

"""Independent models of the two five-axis built-ins, written with plain rotations and
translations (no DH): the tool's pose as the machines' axes place it. Shared by the
closed-form and post-processor tests."""

from __future__ import annotations

import numpy as np


def tr(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def rx(a):
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rz(a):
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def head_head(X, Y, Z, C, A):
    """"five-axis-head-head", joints (X, Y, Z, C, A): slides, C about z, A about x,
    the spindle's z down."""
    return tr(X, Y, Z + 600) @ rz(C) @ tr(0, 0, -150) @ rx(A) @ tr(0, 0, -200) @ rx(np.pi)


def table_table(C, A, X, Y, Z):
    """"five-axis-table-table", joints (C, A, X, Y, Z): the tool in the part frame, the
    A cradle about x through (0, 0, −100), the C table on it, the spindle on the
    slides."""
    part = tr(0, 0, -100) @ rx(A) @ tr(0, 0, 100) @ rz(C)
    return np.linalg.inv(part) @ tr(X, Y, Z + 280) @ rx(np.pi)

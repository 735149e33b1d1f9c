# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""What the batch and the tuner take alike from the command line: seeds and rooms."""

import argparse
import json

from .. import params as P
from ..sim.world import load_room, RoomError


def seeds(text):
    """
    Return the seeds of ``--seeds``: a count N (seeds 1..N), a range A-B, or A,B,C.

    For argparse's ``type=``: a malformed value is an ArgumentTypeError that says why.
    """
    text = str(text).strip()
    try:
        if ',' in text:
            out = [int(s) for s in text.split(',') if s.strip()]
        elif '-' in text[1:]:
            a, b = text.split('-', 1)
            out = list(range(int(a), int(b) + 1))
        else:
            out = list(range(1, int(text) + 1))
    except ValueError:
        out = None
    if not out or any(s < 0 for s in out):
        raise argparse.ArgumentTypeError(
            f'--seeds takes a count N (seeds 1..N), a range such as 9-16 or a list such as '
            f'1,4,7, not {text!r}')
    return out


def seed_range(values):
    """Return seeds as the shortest text ``seeds`` reads back (9-16, 1,4,7)."""
    values = list(values)
    if values == list(range(values[0], values[0] + len(values))):
        return f'{values[0]}-{values[-1]}' if len(values) > 1 else f'{values[0]},'
    return ','.join(str(s) for s in values)


def rooms(names):
    """
    Return {room name: what to load} for built-in names and room files alike.

    Results and folders carry the room's name (the file's ``name``); two rooms with the
    same name are refused, since their rows could not be told apart. A room that cannot
    be loaded is refused with the loader's reason.
    """
    out = {}
    for given in names:
        try:
            name = load_room(given).name
        except RoomError as e:
            raise SystemExit(f'--rooms: {e}') from None
        if name in out:
            raise SystemExit(f'--rooms: {given!r} and {out[name]!r} are both called '
                             f'{name!r}; give each room file its own "name"')
        out[name] = given
    return out


def controller_settings(items, option='--set'):
    """
    Return {name: value} of NAME=VALUE items: rudder_controller parameters, validated.

    A value is read as the parameter's type (a list as JSON); an unknown name or a bad
    value exits with the reason.
    """
    out = {}
    for item in items:
        name, sep, text = item.partition('=')
        try:
            spec = P.spec('rudder_controller', name)
        except KeyError:
            raise SystemExit(f'{option}: rudder_controller has no parameter {name!r}') from None
        if not sep:
            raise SystemExit(f'{option}: {item!r} is not NAME=VALUE')
        try:
            if spec.kind is list:
                value = json.loads(text)
            elif spec.kind is bool:
                value = {'true': True, 'false': False}[text.lower()]
            else:
                value = spec.kind(text)
        except (ValueError, KeyError):
            raise SystemExit(f'{option}: {name} takes a {spec.kind.__name__}, not '
                             f'{text!r}') from None
        reason = P.validate(spec, value)
        if reason:
            raise SystemExit(f'{option}: {reason}')
        out[name] = value
    return out

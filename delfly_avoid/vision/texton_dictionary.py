# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The texton dictionary and its file: the textons, who made them, how they are read and written.

A dictionary file is JSON (``delfly_avoid/texton-dictionary``, version 1), size-capped
and checked field by field before it is used (:meth:`TextonDictionary.load`); a bad file
is a :class:`DictionaryError` with a reason, never a crash. The engine that uses one is
:class:`~delfly_avoid.vision.textons.TextonEntropy`; the SOM that learns one is
:mod:`~delfly_avoid.vision.som`. No rclpy.
"""

import numpy as np

from ..base.configs import quote
from ..base.jsonfiles import read_capped, write_atomic
from ..base.paths import config_path

FORMAT = 'delfly_avoid/texton-dictionary'
VERSION = 1
MAX_FILE_BYTES = 4 * 1024 * 1024     # a 30-texton file is ~20 kB; larger is refused unread
MAX_TEXTONS, MAX_SIDE = 4096, 64


class DictionaryError(ValueError):
    """A dictionary file that cannot be used."""


class TextonDictionary:
    """n textons of w x h gray levels, with the record of how they were made."""

    def __init__(self, textons, w=5, h=5, made_by=None, lattice=None, calibration=None):
        textons = np.asarray(textons, dtype=np.float64)
        if textons.ndim != 2 or textons.shape[1] != w * h:
            raise DictionaryError(f'textons must be n x {w * h}, got {textons.shape}')
        if textons.shape[0] < 2:
            raise DictionaryError('a dictionary needs at least 2 textons')
        if not np.all(np.isfinite(textons)) or textons.min() < 0 or textons.max() > 255:
            raise DictionaryError('texton values must be gray levels in [0, 255]')
        self.textons = np.round(textons).astype(np.float32)
        self.w, self.h = int(w), int(h)
        self.made_by = dict(made_by or {})
        self.lattice = list(lattice) if lattice else None
        # the thresholds calibrated for this dictionary (evaluate_cues --calibrate), if any
        self.calibration = dict(calibration) if isinstance(calibration, dict) else None

    @property
    def n(self):
        """Return the number of textons."""
        return self.textons.shape[0]

    def to_json(self):
        """Return the dictionary as a JSON-serialisable dict (the file format)."""
        return {
            'format': FORMAT,
            'version': VERSION,
            'description': 'Texton dictionary for the appearance variation cue: n textons of '
                           'w x h gray levels (0-255), each a row-major list of w*h integers.',
            'n': self.n, 'w': self.w, 'h': self.h,
            'lattice': self.lattice,
            'made_by': self.made_by,
            **({'calibration': self.calibration} if self.calibration else {}),
            'textons': self.textons.astype(int).tolist(),
        }

    def save(self, path):
        """
        Write the dictionary file atomically (temp file, then rename).

        Parameters
        ----------
        path : str
            The file to write (JSON).

        """
        write_atomic(path, self.to_json())

    @classmethod
    def load(cls, path):
        """
        Read and validate a dictionary file; raise DictionaryError when unusable.

        The file is size-capped before it is read (MAX_FILE_BYTES), parsed defensively
        (deep nesting, huge numbers and NaN are refused) and checked against the schema
        (types, ranges, shapes) before anything is built from it.

        Parameters
        ----------
        path : str
            The dictionary file (JSON).

        Returns
        -------
        TextonDictionary
            The dictionary.

        """
        name = quote(str(path))
        doc = read_capped(path, MAX_FILE_BYTES, DictionaryError, 'dictionary')
        _check_schema(doc, name)
        textons = np.asarray(doc['textons'], dtype=np.float64)
        if textons.shape != (doc['n'], doc['w'] * doc['h']):
            raise DictionaryError(f'{name}: textons have shape {textons.shape}, '
                                  f'header says {doc["n"]} x {doc["w"] * doc["h"]}')
        return cls(textons, doc['w'], doc['h'], doc.get('made_by'), doc.get('lattice'),
                   doc.get('calibration'))


def _int_in(doc, key, lo, hi):
    v = doc.get(key)
    return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi


def _check_schema(doc, name):
    """Refuse anything but the documented layout (no value is trusted before this)."""
    if not isinstance(doc, dict) or doc.get('format') != FORMAT:
        raise DictionaryError(f'{name} is not a {FORMAT} file')
    if doc.get('version') != VERSION:
        raise DictionaryError(f'{name}: unsupported version {quote(doc.get("version"))}')
    for key, lo, hi in (('n', 2, MAX_TEXTONS), ('w', 1, MAX_SIDE), ('h', 1, MAX_SIDE)):
        if not _int_in(doc, key, lo, hi):
            raise DictionaryError(f'{name}: {key} must be an integer in {lo}..{hi}, got '
                                  f'{quote(doc.get(key))}')
    rows = doc.get('textons')
    if not isinstance(rows, list) or len(rows) != doc['n'] or not all(
            isinstance(r, list) and len(r) == doc['w'] * doc['h'] and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in r)
            for r in rows):
        raise DictionaryError(f'{name}: textons must be {doc["n"]} lists of '
                              f'{doc["w"] * doc["h"]} numbers')
    for key in ('made_by', 'calibration'):
        if doc.get(key) is not None and not isinstance(doc[key], dict):
            raise DictionaryError(f'{name}: {key} must be an object')
    lattice = doc.get('lattice')
    if lattice is not None and not (isinstance(lattice, list) and len(lattice) == 2 and all(
            isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in lattice)):
        raise DictionaryError(f'{name}: lattice must be [rows, cols]')


def default_dictionary_path():
    """Return the path of the packaged default dictionary (install share or source tree)."""
    return config_path('textons_default.json')

"""The calibration file's form of a calibration: the one home of ``calibration.yaml``, where its mm and deg are
made and read.

:func:`to_file_dict` turns a calibration's SI fields into the YAML mapping of
``calibration.yaml`` (mm, deg and the parameters' display units);
:func:`from_file_dict` checks such a mapping and turns it back into the
fields. The arithmetic is the one the file has always been written and read
with, so that the same numbers keep their SI values to the bit and a file
read back and written again is the same file:

- out: ``x * to_display`` for parameters, ``x * 1000`` for mm, ``x * 180/pi`` for deg;
- in: ``x / to_display`` for parameters, ``x / 1000`` for mm, ``x * DEG`` for deg.

The file holds 15 significant digits (:func:`mdhcal._yaml.dump_yaml`), so
``in(out(x))`` is not ``x``; :func:`round_trip` gives the fields a file holds.
Fields are passed by name (``Calibration(**fields)``), so that this package
needs the record types but not the :class:`~mdhcal.calibration.calibration.Calibration`
class, whose :meth:`~mdhcal.calibration.calibration.Calibration.from_result` uses it.

Modules, one concept each: :mod:`.document` (the mapping, its keys and order), :mod:`.parameters` (the
identified numbers: parameters, covariance, tracker registration), :mod:`.records` (provenance,
identification, validation, model selection). A new record goes in :mod:`.records` (its ``*_dict`` and
``read_*``) and its key in :data:`.document._KNOWN_KEYS`.
"""

from __future__ import annotations

from .document import CALIBRATION_FORMAT, HEADER, from_file_dict, round_trip, to_file_dict

__all__ = ["CALIBRATION_FORMAT", "HEADER", "from_file_dict", "round_trip", "to_file_dict"]

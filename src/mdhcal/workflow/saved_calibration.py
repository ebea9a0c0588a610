"""A calibration read back from its set: checked against the set, with the set's other files at hand.

::

    saved = mdhcal.workflow.open_calibration("calib/calibration.yaml")
    check = mdhcal.validate(saved, data, urdf=saved.file("corrected.urdf"))

What every reader of a set does (the writer's rules: :mod:`mdhcal.workflow.sets`):
refuse the set when one of its files was edited by hand since, or comes from
another run (:func:`mdhcal.calibration.files.check_calibration_set`), and keep
the calibration's mark when it was written although not trustworthy
(:attr:`SavedCalibration.untrusted`). The jobs take a :class:`SavedCalibration`
wherever they take a calibration; ``update`` records its file as the parent and
``view`` draws its ``corrected.urdf``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .._runs import read_run_id
from ..calibration.calibration import Calibration
from ..calibration.files import check_calibration_set, load_calibration

CORRECTED_URDF = "corrected.urdf"


@dataclass(frozen=True, eq=False)
class SavedCalibration:
    """A calibration file of a set, read and checked (:func:`open_calibration`).

    Attributes:
        path: The ``calibration.yaml`` file.
        calibration: The calibration it holds (SI).
        run_id: The run that wrote the set, or None (a file without one, mdhcal 0.1.0).
    """

    path: Path
    calibration: Calibration
    run_id: str | None

    @property
    def untrusted(self) -> tuple[str, ...]:
        """Why the calibration is not trustworthy, when it was written anyway; () when it is."""
        return self.calibration.untrusted

    def file(self, name: str | Path = CORRECTED_URDF) -> Path:
        """A file of the set: a bare name that is no file here names the set's file (beside the calibration);
        any other path is taken as given."""
        given = Path(name)
        return self.path.parent / given if given.parent == Path(".") and not given.exists() else given

    def wrote(self, path: str | Path) -> bool:
        """Whether ``path`` carries this set's run id (a file of this run, not another's or a foreign one)."""
        return read_run_id(path) == self.run_id


def open_calibration(path: str | Path) -> SavedCalibration:
    """Read the calibration of a set, after checking the set (:func:`mdhcal.calibration.files.check_calibration_set`).

    Raises:
        InputError: naming the file of the set that changed or comes from another run, or the
            file, line and key of the first bad entry of the calibration.
    """
    run_id = check_calibration_set(path)
    return SavedCalibration(Path(path), load_calibration(path), run_id)  # which checks the set again (cheap)

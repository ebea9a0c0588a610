"""Regenerate urdf/kr210_r2700.urdf from urdf/kr210_r2700.mdh.yaml.

    python scripts/make_urdf.py

The test suite regenerates the URDF the same way and compares it with the
committed file, so run this after changing the table.
"""

from __future__ import annotations

from pathlib import Path

from mdhcal.model.mdh_yaml import load_mdh_yaml
from mdhcal.model.urdf import table_to_urdf, write_urdf

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    table = load_mdh_yaml(ROOT / "urdf" / "kr210_r2700.mdh.yaml")
    out = ROOT / "urdf" / "kr210_r2700.urdf"
    write_urdf(table_to_urdf(table), out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

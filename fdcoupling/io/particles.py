# SPDX-License-Identifier: MIT
"""Particles as VTU point clouds in a ``.pvd`` time series (written with meshio)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["ParticleWriter"]


class ParticleWriter:
    """Write particle positions with radius, velocity and angular velocity per time.

    ParaView opens ``<name>.pvd``; show the points with the *Point Gaussian* representation
    scaled by ``radius``. Only call it on one rank (the particle state is the same on all).
    """

    def __init__(self, folder: str | Path, name: str = "particles"):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.name = name
        self.entries: list[tuple[float, str]] = []

    def resume(self, t: float) -> None:
        """Continue an existing series: keep its entries up to time ``t``."""
        pvd = self.folder / f"{self.name}.pvd"
        if pvd.is_file():
            root = ET.parse(pvd).getroot()
            self.entries = [(float(e.get("timestep")), e.get("file")) for e in root.iter("DataSet")
                            if float(e.get("timestep")) <= t * (1 + 1e-12)]
            self._write_pvd()

    def write(self, t: float, particles) -> Path:
        import meshio

        fname = f"{self.name}_{len(self.entries):06d}.vtu"
        n = len(particles)
        mesh = meshio.Mesh(
            particles.x, [("vertex", np.arange(n).reshape(-1, 1))],
            point_data={"radius": particles.radius, "velocity": particles.v,
                        "omega": particles.omega, "id": particles.ids.astype(float)},
        )
        mesh.write(self.folder / fname)
        self.entries.append((t, fname))
        self._write_pvd()
        return self.folder / fname

    def _write_pvd(self) -> None:
        root = ET.Element("VTKFile", type="Collection", version="0.1")
        coll = ET.SubElement(root, "Collection")
        for t, fname in self.entries:
            ET.SubElement(coll, "DataSet", timestep=repr(float(t)), part="0", file=fname)
        tmp = self.folder / f"{self.name}.pvd.tmp"
        ET.ElementTree(root).write(tmp, xml_declaration=True)
        tmp.replace(self.folder / f"{self.name}.pvd")  # complete file at every moment

"""Regenerates the small test meshes of this folder: `python tests/data/meshes/make_meshes.py`.

cube.stl        the unit cube [0, 1]^3
open_cube.stl   the unit cube without its top face (not closed)
l_prism.stl     the L-shaped polygon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) extruded over z in [0, 1]
stairs.stl      the stairwell of tests/data/maps/two_floor.rmap: x in [4, 5], a staircase profile in
                (y, z) rising from the ground floor (z = 0) to the upper floor (z = 2.6), open above
                to z = 5
not_a_mesh.stl  a text file that is no mesh
"""

from pathlib import Path

import numpy as np
import trimesh

from rmc.runtime.geometry import Polygon, triangulate

HERE = Path(__file__).resolve().parent


def prism(profile, lo, hi, axis):
    """A closed mesh: the 2D polygon `profile` extruded from `lo` to `hi` along `axis` (0 = x, 2 = z)."""
    ring = Polygon(tuple(profile))._ring
    n = len(ring)

    def lift(points, t):
        points = np.asarray(points)
        if axis == 2:
            return np.column_stack([points, np.full(len(points), t)])
        return np.column_stack([np.full(len(points), t), points])

    vertices = np.vstack([lift(ring, lo), lift(ring, hi)])
    index = {tuple(p): i for i, p in enumerate(map(tuple, ring))}
    faces = []
    for tri in triangulate(Polygon(tuple(map(tuple, ring)))):
        i, j, k = (index[tuple(p)] for p in tri)
        faces.append((i + n, j + n, k + n))
        faces.append((k, j, i))
    for i in range(n):
        j = (i + 1) % n
        faces.append((i, j, j + n))
        faces.append((i, j + n, i + n))
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def save(mesh, name):
    (HERE / name).write_text(trimesh.exchange.stl.export_stl_ascii(mesh))


def main():
    cube = prism([(0, 0), (1, 0), (1, 1), (0, 1)], 0.0, 1.0, axis=2)
    save(cube, "cube.stl")
    top = [f for f, n in zip(cube.faces, cube.face_normals) if n[2] < 0.5]
    save(trimesh.Trimesh(cube.vertices, top, process=False), "open_cube.stl")
    save(prism([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], 0.0, 1.0, axis=2), "l_prism.stl")
    steps = [(0, 0), (1, 0), (1, 0.65), (2, 0.65), (2, 1.3), (3, 1.3), (3, 1.95), (4, 1.95), (4, 2.6),
             (5, 2.6), (5, 5), (0, 5)]
    save(prism(steps, 4.0, 5.0, axis=0), "stairs.stl")
    (HERE / "not_a_mesh.stl").write_text("this file is not a mesh\n")


if __name__ == "__main__":
    main()

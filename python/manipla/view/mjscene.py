"""A compiled MuJoCo model in a viser scene: a frame per body, a mesh per colour in it.

The geometry is the model's own — boxes, capsules, spheres, cylinders and
meshes in their colours, at their places in their bodies — merged per body
and colour (a cubie is its black body and one mesh per sticker colour),
which keeps the browser's scene small. `update` copies the bodies' poses from an MjData after the
caller has set its joints and run `mj_kinematics`, and sends only the
poses that changed.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import trimesh

HIDDEN_GROUPS = (3, 4, 5)  # MuJoCo's convention: groups 3 and up are hidden by default


def geom_mesh(model: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
    """Geom g as a mesh in its body's frame, coloured; None for a plane or an unknown type."""
    kind, size = model.geom_type[g], model.geom_size[g]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=float(size[0]))
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(height=2 * float(size[1]), radius=float(size[0]), count=[16, 16])
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=float(size[0]), height=2 * float(size[1]), sections=24)
    elif kind == mujoco.mjtGeom.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        v0, nv, f0, nf = (model.mesh_vertadr[m], model.mesh_vertnum[m], model.mesh_faceadr[m], model.mesh_facenum[m])
        mesh = trimesh.Trimesh(
            np.asarray(model.mesh_vert[v0 : v0 + nv]), np.asarray(model.mesh_face[f0 : f0 + nf]), process=False
        )
    else:
        return None
    if kind in (mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_MESH):
        mesh.unmerge_vertices()  # flat faces: each keeps its own normals
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.geom_quat[g])
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = rotation.reshape(3, 3), model.geom_pos[g]
    mesh.apply_transform(transform)
    return mesh


def merged(meshes: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """One mesh of several (trimesh's concatenate, whose result is a mesh when they all are)."""
    mesh = trimesh.util.concatenate(meshes)
    if not isinstance(mesh, trimesh.Trimesh):
        raise TypeError(f"concatenating {len(meshes)} meshes gave a {type(mesh).__name__}")
    return mesh


def _rgb(rgba) -> tuple[int, int, int]:
    r, g, b = (int(v) for v in np.clip(np.round(255 * np.asarray(rgba[:3])), 0, 255))
    return r, g, b


class MujocoScene:
    """The visible geoms of `model` under viser node `root`: one node per body that has any."""

    def __init__(self, server, model: mujoco.MjModel, root: str = "/mujoco"):
        self.server, self.model, self.root = server, model, root
        parts: dict[int, dict[tuple, list[trimesh.Trimesh]]] = {}
        for g in range(model.ngeom):
            if model.geom_group[g] in HIDDEN_GROUPS or model.geom_rgba[g][3] == 0:
                continue
            mesh = geom_mesh(model, g)
            if mesh is not None:
                by_colour = parts.setdefault(int(model.geom_bodyid[g]), {})
                by_colour.setdefault(_rgb(model.geom_rgba[g]), []).append(mesh)
        self.nodes = {}
        for body, colours in parts.items():
            self.nodes[body] = server.scene.add_frame(self.path(body), show_axes=False)
            for k, (colour, meshes) in enumerate(colours.items()):
                whole = merged(meshes)
                server.scene.add_mesh_simple(
                    f"{self.path(body)}/m{k}",
                    np.asarray(whole.vertices, np.float32),
                    np.asarray(whole.faces, np.uint32),
                    color=colour,
                )
        self._sent: dict[int, np.ndarray] = {}

    def path(self, body: int) -> str:
        name = self.model.body(body).name or f"body{body}"
        return f"{self.root}/{name.replace('/', '_')}"

    def update(self, data: mujoco.MjData) -> None:
        """Send the bodies' poses in `data` (those that moved since the last update)."""
        with self.server.atomic():
            for body, node in self.nodes.items():
                now = np.concatenate([data.xpos[body], data.xquat[body]])
                last = self._sent.get(body)
                if last is not None and np.allclose(last, now, atol=1e-7):
                    continue
                node.position, node.wxyz = tuple(data.xpos[body]), tuple(data.xquat[body])
                self._sent[body] = now

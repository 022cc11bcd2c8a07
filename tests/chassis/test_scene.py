"""The rendering scene of a lap (hev_gym.sim.chassis.scene): the track's road as meshes, the
car's wheels, the cameras — and a physics model that the scene leaves untouched."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hev_gym.envs.render import CAMERAS as ENV_CAMERAS
from hev_gym.sim.chassis import make_chassis
from hev_gym.sim.chassis.model import build_mjcf
from hev_gym.sim.chassis.scene import CAMERAS, _slab, scene_mjcf
from hev_gym.sim.tracks import load_track


@pytest.fixture(scope="module")
def mujoco_chassis(vehicle):
    return make_chassis("mujoco", vehicle)


@pytest.fixture(scope="module")
def scene_model(mujoco_chassis):
    return mujoco.MjModel.from_xml_string(scene_mjcf(mujoco_chassis, load_track("reference"), 320, 240))


def _names(model, kind):
    n = {mujoco.mjtObj.mjOBJ_GEOM: model.ngeom, mujoco.mjtObj.mjOBJ_CAMERA: model.ncam,
         mujoco.mjtObj.mjOBJ_MESH: model.nmesh}[kind]
    return [mujoco.mj_id2name(model, kind, i) for i in range(n)]


def test_the_scene_has_the_road_meshes_the_start_line_scale_and_both_cameras(scene_model):
    meshes = _names(scene_model, mujoco.mjtObj.mjOBJ_MESH)
    for name in ("road", "road_lines", "centre_dashes", "kerbs_red", "kerbs_white"):
        assert name in meshes
    geoms = _names(scene_model, mujoco.mjtObj.mjOBJ_GEOM)
    assert {"road", "ground", "bodywork", "cabin", "scale_0", "scale_4"} <= set(geoms)
    assert "top" in _names(scene_model, mujoco.mjtObj.mjOBJ_CAMERA)
    assert CAMERAS == ENV_CAMERAS
    # every scene geom is visual only
    assert not scene_model.geom_contype.any() and not scene_model.geom_conaffinity.any()


def test_the_road_mesh_spans_the_track_and_its_width(scene_model):
    track = load_track("reference")
    road = mujoco.mj_name2id(scene_model, mujoco.mjtObj.mjOBJ_MESH, "road")
    a, n = scene_model.mesh_vertadr[road], scene_model.mesh_vertnum[road]
    gid = mujoco.mj_name2id(scene_model, mujoco.mjtObj.mjOBJ_GEOM, "road")
    data = mujoco.MjData(scene_model)
    mujoco.mj_kinematics(scene_model, data)
    local = scene_model.mesh_vert[a:a + n]
    world = local @ data.geom_xmat[gid].reshape(3, 3).T + data.geom_xpos[gid]
    s = np.linspace(0.0, track.length_m, 4000, endpoint=False)
    cx, cy = track.position(s)
    d = np.hypot(world[:, None, 0] - cx[None], world[:, None, 1] - cy[None]).min(axis=1)
    assert d.max() == pytest.approx(track.width_m / 2.0, abs=0.05)  # the edges, ±w/2
    near = np.hypot(cx[:, None] - world[None, :, 0], cy[:, None] - world[None, :, 1]).min(axis=1)
    assert near.max() < track.width_m  # no stretch of the centreline without road


def test_the_scene_has_the_physics_models_bodies_and_joints_and_spokes_on_each_wheel(
        scene_model, mujoco_chassis):
    phys = mujoco_chassis.model
    assert (scene_model.nq, scene_model.nv, scene_model.nbody, scene_model.njnt) == (
        phys.nq, phys.nv, phys.nbody, phys.njnt)
    for i in range(phys.nbody):
        assert mujoco.mj_id2name(scene_model, mujoco.mjtObj.mjOBJ_BODY, i) ==\
            mujoco.mj_id2name(phys, mujoco.mjtObj.mjOBJ_BODY, i)
    np.testing.assert_array_equal(scene_model.body_mass, phys.body_mass)
    wheel = mujoco.mj_name2id(scene_model, mujoco.mjtObj.mjOBJ_BODY, "wheel_FL")
    assert int((scene_model.geom_bodyid == wheel).sum()) >= 4  # tyre, rim and two spokes


def test_the_physics_model_is_the_one_built_without_a_scene(mujoco_chassis):
    ch = mujoco_chassis
    assert ch.xml == build_mjcf(ch.setup, ch.options, ch.physics_dt_s)
    assert "<mesh" not in ch.xml and 'type="mesh"' not in ch.xml and "kerb" not in ch.xml


def test_slab_faces_point_outwards():
    left = np.array([[0.0, 1.0], [1.0, 1.0], [2.0, 1.2]])
    right = np.array([[0.0, -1.0], [1.0, -1.0], [2.0, -0.8]])
    verts, faces = _slab(left, right, 0.0, 0.1)
    v = np.asarray(verts)
    # a closed, outward-wound surface encloses a positive volume (divergence theorem)
    vol = sum(np.dot(v[a], np.cross(v[b], v[c])) for a, b, c in faces) / 6.0
    area = 2.0 + 2.0  # two 1 m long, 2 m wide parallelograms
    assert vol == pytest.approx(area * 0.1, rel=1e-9)

"""The browser viewer of a checkpoint, on viser (the web viewer nerfstudio is built on): a local server, the
scene and the controls in the page, meshing on a background worker (`deepcurrents.viewer.worker`).

Every change of a control submits a job: the surface at the coarse resolution (dense, fast), then at the fine
one (adaptive: fine only near the level set), each shown when it is ready unless a newer change replaced it.
Each surface shown is also reported on stdout as one JSON line, ``viewer-event {...}`` (what the browser test
and the latency benchmark read).
"""

from __future__ import annotations

import copy
import json
import math
import sys
import threading
import time
from pathlib import Path

import numpy as np

from deepcurrents.cli import user_error_in
from deepcurrents.config.mesh import MIN_MESH_RESOLUTION
from deepcurrents.config.viewer import MAX_FINE_RESOLUTION, ViewerSettings
from deepcurrents.errors import ConfigError
from deepcurrents.geometry.loops import DEFAULT_CONTROL_POINTS, LoopEdit, control_indices, edit_loop
from deepcurrents.utils.atomic import atomic_path, export_mesh_atomic
from deepcurrents.viewer.loop_colors import direction_colors
from deepcurrents.viewer.views import CurrentView, ShapeSpaceView, ViewMesh, slice_colors
from deepcurrents.viewer.worker import LatestWins

# The first answer to a change (dense) and the one that follows (adaptive); the top of the resolution control.
DEFAULT_COARSE_RESOLUTION = ViewerSettings.coarse
DEFAULT_FINE_RESOLUTION = ViewerSettings.fine
# Pixels per side of the slice image, coarse then fine (the slice costs n² evaluations of ω).
SLICE_PIXELS = (48, 160)
# Drawing: the loops' thickness and the arrows marking their direction, as fractions of the mesh box's width.
LOOP_THICKNESS = 0.004
ARROWS_PER_LOOP = 4
# The first view: at this many bounding-sphere radii from the centre (the page's 75° field of view fits the
# sphere from 1.64 radii), and from the boundary's side when the loops sit this far (in radii) off the centre.
CAMERA_DISTANCE, LOOP_OFFSET_FOR_SIDE_VIEW = 2.2, 0.2
SURFACE_COLOR, REMOVED_COLOR, TARGET_COLOR = (222, 170, 140), (150, 150, 160), (40, 150, 70)
TARGET_POINT_SIZE = 0.0025  # the target's vertices, as a fraction of the box width
HANDLE_SIZE = 0.035  # the control points' drag gizmos, as a fraction of the box width
# Limits of the per-loop controls (the §5.3 augmentation draws scales in [0.85, 1.15] and rotations of ±10°:
# the controls go beyond it, to show where the shape space stops following).
SCALE_RANGE, ROTATION_RANGE_DEG = (0.5, 1.5), 45.0


def emit(event: str, **fields) -> None:
    """One machine-readable line on stdout (see the module docstring)."""
    print("viewer-event " + json.dumps({"event": event, "time": time.time(), **fields}), flush=True)


class Viewer:
    """The viewer of one `CurrentView` on a viser server, which the constructor starts; `close` stops it."""

    def __init__(self, view: CurrentView, host: str = "127.0.0.1", port: int = 8080,
                 coarse: int = DEFAULT_COARSE_RESOLUTION, fine: int = DEFAULT_FINE_RESOLUTION,
                 out_dir: Path | None = None):
        import viser

        self.view, self.coarse = view, coarse
        self.state = view.default_state()
        self.out_dir = Path(out_dir) if out_dir else view.run_dir / "view"
        check_host(host)  # viser retries an address it cannot bind on 1000 ports, then waits forever
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        try:
            self._start(fine)
        except BaseException:
            if hasattr(self, "worker"):
                self.worker.close()
            self.server.stop()  # no server left running behind an error
            raise

    def _start(self, fine: int) -> None:
        view = self.view
        self.worker = LatestWins(on_error=self._job_failed)
        self.shown: ViewMesh | None = None
        self._removed = None  # the scene handle of the removed parts, while shown
        self._slice = self._target = None  # scene handles, once drawn
        self._loop_handles: list = []  # the loops' segments and arrows
        self.mesh_count = 0
        self.saved = 0
        self._lock = threading.Lock()
        lo, hi = view.bounds
        self.width = hi - lo
        self.server.scene.set_up_direction("+z")
        target = view.target(self.state)
        loops = view.loops(self.state)
        position, look_at = framing(target[0] if target is not None else np.concatenate(loops), loops)
        self.server.initial_camera.position, self.server.initial_camera.look_at = position, look_at
        self.centre = np.asarray(look_at)  # the slice starts through it
        self._build_gui(fine)
        self._draw_target()
        self.request_surface()

    # --- the page -------------------------------------------------------------------------------------------
    def _build_gui(self, fine: int) -> None:
        gui, v = self.server.gui, self.view
        gui.configure_theme(control_width="large")
        gui.add_markdown(f"**{v.name}** · {v.kind}  \n`{v.ckpt}`")
        self.status = gui.add_markdown("meshing …")
        with gui.add_folder("Surface"):
            self.show_removed = gui.add_checkbox("Pruned / trimmed parts", False,
                                                 hint="the rest of the level set: |ω| < δ, and the rim outside Γ")
            self.show_target = gui.add_checkbox("Target mesh", False, disabled=v.target(self.state) is None)
            self.show_loops = gui.add_checkbox("Boundary loops", True, hint="coloured blue → red along their direction")
            self.fine = gui.add_slider("Fine resolution", MIN_MESH_RESOLUTION, max(fine, MAX_FINE_RESOLUTION), 1, fine)
            self.adaptive = gui.add_checkbox("Adaptive fine pass", True, hint="fine grid only near the level set")
            self.save = gui.add_button("Save mesh (.ply) + screenshot")
        with gui.add_folder("Slice"):
            self.show_slice = gui.add_checkbox("Show slice", False)
            self.slice_axis = gui.add_dropdown("Normal axis", ("x", "y", "z"), initial_value="y")
            lo, hi = v.bounds
            self.slice_offset = gui.add_slider("Offset", lo, hi, self.width / 200, round(float(self.centre[1]), 3))
            self.slice_quantity = gui.add_dropdown("Quantity", ("|ω| (log)", "f − s"), initial_value="|ω| (log)")
        for h in (self.show_removed, self.show_target, self.show_loops):
            h.on_update(lambda _: self._apply_visibility())
        self.fine.on_update(lambda _: self.request_surface())
        self.adaptive.on_update(lambda _: self.request_surface())
        for h in (self.show_slice, self.slice_axis, self.slice_offset, self.slice_quantity):
            h.on_update(lambda _: self.request_slice())
        self.save.on_click(self._save)
        if isinstance(v, ShapeSpaceView):
            self._build_shape_space_gui()
        if v.run_metrics:
            with gui.add_folder("Run metrics", expand_by_default=False):
                rows = "\n".join(f"| {k} | {x:.5g} |" for k, x in list(v.run_metrics.items())[:16])
                gui.add_markdown(f"| metric | value |\n|---|---:|\n{rows}")

    def _build_shape_space_gui(self) -> None:
        gui, v, s = self.server.gui, self.view, self.state
        with gui.add_folder("Shape space"):
            self.shape_a = gui.add_dropdown("Shape A", tuple(v.shapes), initial_value=s.shape_a)
            self.shape_b = gui.add_dropdown("Shape B", tuple(v.shapes), initial_value=s.shape_b)
            self.code_t = gui.add_slider("Code blend A → B", 0.0, 1.0, 0.05, 0.0)
            self.boundary_t = gui.add_slider("Boundary blend A → B", 0.0, 1.0, 0.05, 0.0)
        with gui.add_folder("Loop edits"):
            self.loop = gui.add_dropdown("Loop", tuple(f"loop {i}" for i in range(v.num_loops)), initial_value="loop 0")
            self.scale = gui.add_slider("Scale", *SCALE_RANGE, 0.01, 1.0)
            r = ROTATION_RANGE_DEG
            self.rotate = gui.add_vector3("Rotate (deg)", (0.0, 0.0, 0.0), min=(-r, -r, -r), max=(r, r, r), step=1.0)
            d = 0.25 * self.width
            self.translate = gui.add_vector3("Translate", (0.0, 0.0, 0.0), min=(-d, -d, -d), max=(d, d, d),
                                             step=self.width / 200)
            self.drag = gui.add_checkbox("Drag control points", False,
                                         hint=f"{DEFAULT_CONTROL_POINTS} handles on the loop; drag one to bend it")
            self.reset = gui.add_button("Reset this loop")
        for h in (self.shape_a, self.shape_b, self.code_t, self.boundary_t):
            h.on_update(lambda _: self._shape_changed())
        for h in (self.scale, self.rotate, self.translate):
            h.on_update(lambda _: self._edit_changed())
        self.loop.on_update(lambda _: self._loop_selected())
        self.drag.on_update(lambda _: self._draw_controls())
        self.reset.on_click(lambda _: self._reset_loop())
        self._handles: list = []

    # --- controls → state -------------------------------------------------------------------------------------
    def _loop_index(self) -> int:
        return int(self.loop.value.split()[-1])

    def _shape_changed(self) -> None:
        s = self.state
        s.shape_a, s.shape_b = self.shape_a.value, self.shape_b.value
        s.code_t, s.boundary_t = float(self.code_t.value), float(self.boundary_t.value)
        self._draw_target()
        self._draw_controls()
        self.request_surface()

    def _edit_changed(self) -> None:
        e = self.state.edits[self._loop_index()]
        e.scale, e.rotate_deg, e.translate = float(self.scale.value), tuple(self.rotate.value), tuple(self.translate.value)
        self._draw_controls()
        self.request_surface()

    def _loop_selected(self) -> None:
        e = self.state.edits[self._loop_index()]
        self.scale.value, self.rotate.value, self.translate.value = e.scale, e.rotate_deg, e.translate
        self._draw_controls()

    def _reset_loop(self) -> None:
        self.state.edits[self._loop_index()] = LoopEdit()
        self._loop_selected()
        self.request_surface()

    def _draw_controls(self) -> None:
        """The control-point gizmos of the selected loop (when dragging is on), at the edited loop's controls."""
        for h in self._handles:
            h.remove()
        self._handles = []
        if not self.drag.value:
            return
        i = self._loop_index()
        edit = self.state.edits[i]
        blended = self.view.blended_loops(self._state_without_edit(i))[i]
        controls = control_indices(len(blended), DEFAULT_CONTROL_POINTS, blended)
        starts = edit_loop(blended, edit.rigid())[controls]
        for k, start in enumerate(starts):
            h = self.server.scene.add_transform_controls(f"/controls/{k}", scale=HANDLE_SIZE * self.width,
                                                         disable_rotations=True,
                                                         position=tuple(start + edit.control_offsets[k]))

            def moved(_, k=k, h=h, start=start, loop=i):
                # the offsets come last in the edit: the handle's displacement is the control point's offset
                self.state.edits[loop].control_offsets[k] = np.asarray(h.position) - start
                self.request_surface()

            h.on_update(moved)
            self._handles.append(h)

    def _state_without_edit(self, i: int):
        s = copy.deepcopy(self.state)
        s.edits[i] = LoopEdit()
        return s

    # --- jobs -------------------------------------------------------------------------------------------------
    def request_surface(self) -> int:
        """Submit the coarse-then-fine meshing of the current state; the slice follows if shown."""
        state, fine, adaptive = copy.deepcopy(self.state), int(self.fine.value), bool(self.adaptive.value)
        v = self.view
        if isinstance(v, ShapeSpaceView):
            waiting = [lb for lb in (state.shape_a, state.shape_b) if not v.is_fitted(lb)]
            if waiting:
                self.status.content = (f"fitting the code of {' and '.join(waiting)} ({v.evaluation.fit_steps} steps, network "
                                       "frozen) …")
        stages = [(lambda r=self.coarse: v.mesh(state, r), lambda m: self._show(m, "coarse", generation))]
        if fine > self.coarse:
            stages.append((lambda: v.mesh(state, fine, adaptive), lambda m: self._show(m, "fine", generation)))
        generation = self.worker.submit("surface", stages)
        emit("request", generation=generation, stages=len(stages))
        self._draw_loops(v.loops(state))  # the edited Γ at once; the surface follows
        self.request_slice()
        return generation

    def request_slice(self) -> None:
        if not self.show_slice.value:
            if self._slice is not None:
                self._slice.remove()
                self._slice = None
            return
        state = copy.deepcopy(self.state)
        axis = "xyz".index(self.slice_axis.value)
        offset, quantity = float(self.slice_offset.value), "omega" if self.slice_quantity.value.startswith("|") else "f"
        stages = [(lambda n=n: self.view.slice(state, axis, offset, n), lambda img: self._show_slice(img, quantity))
                  for n in SLICE_PIXELS]
        self.worker.submit("slice", stages)

    def _job_failed(self, key: str, e: BaseException) -> None:
        err = user_error_in(e)
        line = f"{key} failed: {err or f'{type(e).__name__}: {e}'}"
        self.status.content = f"**error** — {line}"
        emit("error", key=key, message=line)
        if err is None:
            import traceback

            traceback.print_exception(e, file=sys.stderr)

    # --- drawing ----------------------------------------------------------------------------------------------
    def _show(self, m: ViewMesh, stage: str, generation: int) -> None:
        scene = self.server.scene
        with self._lock:
            self.shown = m
            self.mesh_count += 1
            if len(m.faces):
                scene.add_mesh_simple("/surface", m.vertices.astype(np.float32),
                                                      m.faces.astype(np.uint32), color=SURFACE_COLOR, side="double")
            else:
                scene.add_mesh_simple("/surface", np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.uint32),
                                      visible=False)
            self._draw_removed()  # (the loops of this mesh were drawn when it was requested)
            err = "" if math.isnan(m.boundary_error) else f" · boundary error {m.boundary_error:.4f}"
            self.status.content = (f"mesh #{self.mesh_count} ({stage}, {m.resolution}³): {len(m.faces)} faces in "
                                   f"{m.seconds:.2f} s{err}" + (f"  \n{m.note}" if m.note else ""))
        emit("mesh", generation=generation, stage=stage, resolution=m.resolution, count=self.mesh_count,
             vertices=len(m.vertices), faces=len(m.faces), digest=m.digest(), seconds=round(m.seconds, 4),
             boundary_error=None if math.isnan(m.boundary_error) else m.boundary_error)

    def _draw_removed(self) -> None:
        """The removed parts of the shown level set, sent only while their toggle is on (at 128³ they can hold
        hundreds of thousands of faces: not worth a transfer per change when hidden)."""
        if self._removed is not None:
            self._removed.remove()
            self._removed = None
        m = self.shown
        if self.show_removed.value and m is not None and len(m.removed_faces):
            self._removed = self.server.scene.add_mesh_simple(
                "/removed", m.removed_vertices.astype(np.float32), m.removed_faces.astype(np.uint32),
                color=REMOVED_COLOR, opacity=0.35, side="double")

    def _draw_loops(self, loops: list[np.ndarray]) -> None:
        """Γ as segments coloured along its direction, with arrows; the handles are kept for the toggle."""
        scene, visible, handles = self.server.scene, bool(self.show_loops.value), []
        for i, lp in enumerate(loops):
            seg = np.stack([lp, np.roll(lp, -1, axis=0)], 1).astype(np.float32)
            colors = direction_colors(len(seg))
            handles.append(scene.add_line_segments(f"/loops/{i}", seg, np.repeat(colors[:, None], 2, axis=1),
                                                   thickness=LOOP_THICKNESS * self.width, visible=visible))
            k = np.linspace(0, len(lp), ARROWS_PER_LOOP, endpoint=False).astype(int)
            tangent = seg[k, 1] - seg[k, 0]
            tangent *= 0.04 * self.width / np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
            handles.append(scene.add_arrows(f"/loops/{i}/direction", np.stack([seg[k, 0], seg[k, 0] + tangent], 1),
                                            colors[k], shaft_radius=0.003 * self.width, head_radius=0.008 * self.width,
                                            head_length=0.015 * self.width, visible=visible))
        self._loop_handles = handles

    def _draw_target(self) -> None:
        t = self.view.target(self.state)
        if t is None:
            return
        v, _, _ = t  # drawn as points: a translucent mesh z-fights with a close reconstruction
        self._target = self.server.scene.add_point_cloud(
            "/target", v.astype(np.float32), TARGET_COLOR, point_size=TARGET_POINT_SIZE * self.width,
            point_shape="circle", visible=bool(self.show_target.value))

    def _apply_visibility(self) -> None:
        """The toggles: the loops and the target are only shown or hidden, the removed parts sent or dropped."""
        with self._lock:
            self._draw_removed()
            if self._target is not None:
                self._target.visible = bool(self.show_target.value)
            for h in self._loop_handles:
                h.visible = bool(self.show_loops.value)

    def _show_slice(self, img, quantity: str) -> None:
        rgb = slice_colors(img, quantity, self.view.prune_delta)
        lo, hi = img.bounds
        centre = np.full(3, 0.5 * (lo + hi))
        centre[img.axis] = img.offset
        # the image lies in its frame's xy plane, +x its columns and +y its rows' upward direction: map them to
        # the plane's (u, v) axes
        rot = np.zeros((3, 3))
        rot[img.axes[0], 0], rot[img.axes[1], 1], rot[img.axis, 2] = 1.0, 1.0, 1.0  # (u, v, axis): right-handed
        self._slice = self.server.scene.add_image("/slice", rgb, hi - lo, hi - lo, wxyz=_quaternion(rot),
                                                  position=tuple(centre))

    def _save(self, event) -> None:
        """Write the shown mesh as .ply and the page's view as .png into the run's view/ folder (atomic)."""
        import trimesh

        with self._lock:
            m = self.shown
        if m is None or not len(m.faces):
            msg = "nothing to save yet: no surface is shown"
        else:
            self.saved += 1
            stem = self.out_dir / f"view_{time.strftime('%Y%m%d-%H%M%S')}_{self.saved:03d}"
            self.out_dir.mkdir(parents=True, exist_ok=True)
            export_mesh_atomic(trimesh.Trimesh(m.vertices, m.faces, process=False), stem.with_suffix(".ply"))
            msg = f"wrote {stem.with_suffix('.ply')}"
            client = getattr(event, "client", None)
            if client is not None:
                from PIL import Image

                image = client.get_render(height=720, width=1280, transport_format="png", timeout=20)
                with atomic_path(stem.with_suffix(".png")) as tmp:
                    Image.fromarray(image).save(tmp, format="PNG")
                msg += f" and {stem.with_suffix('.png').name}"
            emit("saved", mesh=str(stem.with_suffix(".ply")))
        self.status.content = msg
        print(f"viewer: {msg}", flush=True)

    # --- running ----------------------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    def close(self) -> None:
        self.worker.close()
        self.server.stop()


def check_host(host: str) -> None:
    """`ConfigError` naming the host when this machine cannot listen on it (unknown name, not its address)."""
    import socket

    try:
        family = socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)[0][0]
        with socket.socket(family, socket.SOCK_STREAM) as s:
            s.bind((host, 0))
    except (OSError, UnicodeError) as e:
        raise ConfigError(f"host={host}: cannot serve on it ({getattr(e, 'strerror', None) or e}); use 127.0.0.1 "
                          "(this machine) or 0.0.0.0 (every interface)") from None


def framing(points: np.ndarray, loops: list[np.ndarray]) -> tuple[tuple, tuple]:
    """(camera position, look-at point) that frame `points` (n, 3) from the side of its boundary: looking at the
    box centre from between the loops' side and across, a little from above, so that the surface and where it
    ends are both in view (loops around the centre, as on minimal surfaces: a fixed oblique view)."""
    lo, hi = points.min(0), points.max(0)
    centre, radius = 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
    out = np.mean([lp.mean(0) for lp in loops], axis=0) - centre if loops else np.zeros(3)
    up = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(out) < LOOP_OFFSET_FOR_SIDE_VIEW * radius:
        d = np.array([0.6, -1.0, 0.5])
    else:
        o = out / np.linalg.norm(out)
        side = np.cross(o, up) if abs(o @ up) < 0.9 else np.cross(o, [1.0, 0.0, 0.0])
        d = 0.8 * side / np.linalg.norm(side) + 0.6 * o + 0.35 * up
    d /= np.linalg.norm(d)
    return tuple(centre + CAMERA_DISTANCE * radius * d), tuple(centre)


def _quaternion(r: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(r).as_quat()
    return float(w), float(x), float(y), float(z)

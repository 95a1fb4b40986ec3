"""The paper's figures over the link's mesh: Fig. 13 (first six mode shapes), Fig. 15 (static von
Mises field at the instant of the largest roller force), Fig. 16 (static vs dynamic at that
instant, and the modal-truncation comparison), rendered from the boundary faces of the hex mesh
(matplotlib 3-D, link frame: x along the pitch, z across the track, y up).
"""

from __future__ import annotations

import numpy as np

from track_fe.stress import von_mises
from track_twin.report.context import Context, Figure, new_figure, save, shade_regions

__all__ = ["MESH_FIGURES", "boundary_faces"]

MPA = 1e-6
_HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
PAPER_FREQUENCIES_HZ = (600.27, 633.47, 875.96, 876.94, 1439.16, 1726.65)


def boundary_faces(hexes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(faces (F, 4) corner-node indices, element of each face (F,)) of the faces that belong to
    one element only (the mesh's surface)."""
    faces = hexes[:, _HEX_FACES].reshape(-1, 4)
    elem = np.repeat(np.arange(hexes.shape[0]), 6)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    keep = cnt[inv.ravel()] == 1
    return faces[keep], elem[keep]


def _draw(ax, nodes, faces, values, cmap, vmin, vmax, view=(22, -58)):
    from matplotlib import colormaps, colors
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    P = nodes[:, [0, 2, 1]]                         # plot axes: x, z (width), y (up)
    norm = colors.Normalize(vmin=vmin, vmax=vmax)
    col = Poly3DCollection(P[faces], facecolors=colormaps[cmap](norm(values)), edgecolors=(0, 0, 0, 0.15),
                           linewidths=0.2)
    ax.add_collection3d(col)
    lo, hi = P.min(axis=0), P.max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.view_init(*view)
    ax.set_xlabel("x (m)", fontsize=7, labelpad=-6)
    ax.set_ylabel("z (m)", fontsize=7, labelpad=-4)
    ax.set_zlabel("y (m)", fontsize=7, labelpad=-8)
    ax.tick_params(labelsize=5, pad=-2)
    return norm


def fig13_modes(ctx: Context) -> Figure:
    import matplotlib.pyplot as plt
    from matplotlib import cm

    link = ctx.cfg.link
    nodes, hexes = link.mesh.nodes, link.mesh.hexes
    faces, _ = boundary_faces(hexes)
    size = float(np.ptp(nodes, axis=0).max())
    fig = plt.figure(figsize=(10, 6.4))
    freqs = link.frequencies_hz[:6]
    mags = []
    for k in range(6):
        u = link.mode_shape(k)
        scale = 0.08 * size / max(float(np.abs(u).max()), 1e-30)
        mag = np.linalg.norm(u, axis=1)
        mags.append(mag)
        ax = fig.add_subplot(2, 3, k + 1, projection="3d")
        _draw(ax, nodes + scale * u, faces, mag[faces].mean(axis=1) / max(float(mag.max()), 1e-30), "viridis", 0.0, 1.0)
        ax.set_title(f"mode {k + 1}: {freqs[k]:.1f} Hz\n(paper: {PAPER_FREQUENCIES_HZ[k]:.2f} Hz)", fontsize=9)
    fig.subplots_adjust(left=0.0, right=0.9, bottom=0.03, top=0.88, wspace=0.05, hspace=0.15)
    fig.colorbar(cm.ScalarMappable(cmap="viridis"), cax=fig.add_axes((0.92, 0.2, 0.015, 0.6)),
                 label="|mode displacement| / max")
    fig.suptitle("Fig. 13 analogue: first six elastic modes of the free-free link (deformation exaggerated)")
    name = save(fig, ctx, "fig13_mode_shapes.png", tight=False)
    return Figure("13", name, "First six mode shapes", "Elastic modes 1-6 of the link (free-free, rigid-body "
                  "modes removed), surface of the 20-node brick mesh drawn through its corner nodes, coloured by "
                  "the displacement magnitude; the paper's frequencies beside ours.",
                  {"frequencies_hz": np.asarray(freqs), "max_displacement": np.array([m.max() for m in mags])})


def fig15_static_field(ctx: Context) -> Figure:
    import matplotlib.pyplot as plt
    from matplotlib import cm

    inst, link = ctx.rec.instant, ctx.cfg.link
    vm = von_mises(inst.field_static)
    faces, elem = boundary_faces(link.mesh.hexes)
    fig = plt.figure(figsize=(10, 4.6))
    vmax = float(vm.max())
    for k, view in enumerate(((22, -58), (22, 122))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        norm = _draw(ax, link.mesh.nodes, faces, vm[elem] * MPA, "jet", 0.0, vmax * MPA, view=view)
        p = link.monitor_points[ctx.mon]
        ax.scatter([p[0]], [p[2]], [p[1]], color="k", s=25, depthshade=False)
        ax.set_title("view from the front-left" if k == 0 else "view from the rear-right", fontsize=9)
    fig.subplots_adjust(left=0.0, right=0.88, bottom=0.03, top=0.86, wspace=0.05)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="jet"), cax=fig.add_axes((0.9, 0.15, 0.015, 0.65)),
                 label="von Mises (MPa)")
    fig.suptitle(f"Fig. 15 analogue: static von Mises of link {ctx.link} at t = {inst.t:.3f} s "
                 f"(largest roller force, {inst.roller_force / 1e3:.1f} kN)")
    name = save(fig, ctx, "fig15_static_von_mises.png", tight=False)
    return Figure("15", name, "Static von Mises field", f"The paper's static analysis of link {ctx.link} at the "
                  f"instant of its largest roller contact force (contact and joint forces, inertia neglected, "
                  "inertia-relief statics): element-average von Mises over the surface; the dot is the "
                  f"monitored point of element {ctx.element} ({ctx.element_name}).",
                  {"von_mises": vm, "t": np.array(inst.t)})


def fig16_static_dynamic(ctx: Context) -> Figure:
    inst, rec = ctx.rec.instant, ctx.rec
    st, dy = von_mises(inst.field_static), von_mises(inst.field_dynamic)
    fig, ax = new_figure(2, 2, height=3.4, width=10.0)
    a = ax[0, 0]
    a.plot(st * MPA, dy * MPA, ".", ms=2, color="k")
    lim = max(float(st.max()), float(dy.max())) * MPA * 1.05
    a.plot([0, lim], [0, lim], "r-", lw=0.8, label="dynamic = static")
    a.set_xlabel("static von Mises (MPa)")
    a.set_ylabel("dynamic von Mises (MPa)")
    a.set_title(f"(a) every element, t = {inst.t:.3f} s", fontsize=9, loc="left")
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    a = ax[0, 1]
    kinds = (("static", "static (exact statics)"), ("dynamic", "dynamic (mode acceleration)"),
             ("static_md", f"static, {ctx.cfg.link.n_modes} modes only"),
             ("dynamic_md", f"dynamic, {ctx.cfg.link.n_modes}-mode displacement sum"))
    vals = np.array([von_mises(getattr(inst, k)) for k, _ in kinds])           # (4, n_mon)
    w = 0.2
    x = np.arange(len(rec.names))
    for k, (_, lab) in enumerate(kinds):
        a.bar(x + (k - 1.5) * w, vals[k] * MPA, w, label=lab)
    a.set_xticks(x, rec.names, fontsize=7)
    a.set_ylabel("von Mises (MPa)")
    a.set_title("(b) monitored points at the same instant", fontsize=9, loc="left")
    a.legend(fontsize=6)
    gs = ax[1, 0].get_gridspec()
    ax[1, 0].remove()
    ax[1, 1].remove()
    a = fig.add_subplot(gs[1, :])
    li, m = rec.link_index(ctx.link), ctx.mon
    shade_regions(a, ctx)
    for key, lab, sty in (("total", "dynamic (mode acceleration)", "k-"), ("static", "static analysis", "r--"),
                          ("dynamic_md", f"dynamic, {ctx.cfg.link.n_modes}-mode displacement sum", "b-")):
        a.plot(ctx.t, rec.vm[key][:, li, m] * MPA, sty, lw=0.8, label=lab)
    a.axvline(inst.t, color="tab:red", lw=0.8, ls=":")
    a.set_xlim(ctx.t[0], ctx.t[-1])
    a.set_xlabel("time t (s)")
    a.set_ylabel("von Mises (MPa)")
    a.set_title(f"(c) element {ctx.element} ({ctx.element_name}) of link {ctx.link} over the run", fontsize=9,
                loc="left")
    a.legend(fontsize=7, loc="upper left")
    a.grid(alpha=0.3)
    fig.suptitle(f"Fig. 16 analogue: static vs dynamic stresses of link {ctx.link} at t = {inst.t:.3f} s")
    name = save(fig, ctx, "fig16_static_vs_dynamic.png")
    return Figure("16", name, "Static vs dynamic stress", "(a) element-average von Mises of every element, dynamic "
                  "against static, at the instant of the largest roller force; (b) the monitored points: exact "
                  "static analysis, dynamic (mode acceleration: exact statics plus the retained modes' dynamic "
                  "correction), and both through the retained modes only (plain mode-displacement sum, the "
                  "modal-truncation effect); (c) the same at the figures' element over the whole run.",
                  {"static": st, "dynamic": dy, "monitored": vals, "t": ctx.t,
                   "total": rec.vm["total"][:, li, m], "static_history": rec.vm["static"][:, li, m],
                   "md_history": rec.vm["dynamic_md"][:, li, m]})


MESH_FIGURES = (fig13_modes, fig15_static_field, fig16_static_dynamic)

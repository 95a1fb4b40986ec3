"""The paper's time-history figures (2-11, 17-22) from a bag: one function per figure, each
writes a PNG into the report folder and returns a :class:`~track_twin.report.context.Figure`
holding the arrays it plotted (tests compare them with the bag decoded independently).

Figures 2-11 plot the bag's state topics directly; 17-20 the bag's /track/link_stress (the
twin's own output); 21-22 the per-group responses recomputed from the bag's state topics.
Backgrounds are shaded by the link's region (sprocket, upper span, idler, ground, lower span).
"""

from __future__ import annotations

import numpy as np

from track_core.contract import GROUND, IDLER, LOWER_ROLLERS, SPROCKET, UPPER_ROLLER
from track_twin.report.context import Context, Figure, new_figure, save, shade_regions
from track_twin.report.recompute import ROLLERS

__all__ = ["TIME_FIGURES"]

MPA = 1e-6


def _ids(bodies) -> str:
    """'5-12': a run of consecutive body ids as the captions name it."""
    return f"{bodies[0]}-{bodies[-1]}"


def _time_axes(ctx: Context, axes, ylabels, legend_first=True):
    for k, (ax, yl) in enumerate(zip(axes, ylabels)):
        shade_regions(ax, ctx, legend=legend_first and k == 0)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        ax.set_xlim(ctx.t[0], ctx.t[-1])
    axes[-1].set_xlabel("time t (s)")


def fig02_displacement(ctx: Context) -> Figure:
    b = ctx.data.body(ctx.link)
    dx, dy = b["x"] - b["x"][0], b["y"] - b["y"][0]
    fig, ax = new_figure(2, 1, sharex=True)
    ax[0, 0].plot(ctx.t, dx, "k", lw=1)
    ax[1, 0].plot(ctx.t, dy, "k", lw=1)
    _time_axes(ctx, ax[:, 0], ["horizontal displacement x (m)", "vertical displacement y (m)"])
    fig.suptitle(f"Fig. 2 analogue: motion of track link {ctx.link} (ground frame, from t = {ctx.t[0]:.3f} s)")
    name = save(fig, ctx, "fig02_link_motion.png")
    return Figure("2", name, f"Motion of track link {ctx.link}",
                  f"Horizontal and vertical displacement of link {ctx.link}'s centre of mass from its position at "
                  f"t = {ctx.t[0]:.3f} s (/track/body_states).", {"t": ctx.t, "dx": dx, "dy": dy})


def fig03_track_shape(ctx: Context) -> Figure:
    from matplotlib.patches import Circle

    d, veh = ctx.data, ctx.cfg.veh
    c = veh.cfg
    times = np.linspace(ctx.t[0], ctx.t[-1], 5)
    idx = [int(np.argmin(np.abs(ctx.t - tt))) for tt in times]
    numbering = ctx.numbering
    li = [d.body_index(k) for k in numbering.links]
    j = numbering.links.index(ctx.link)                 # the report link among them
    radii = {SPROCKET: c.sprocket.pitch_diameter / 2, IDLER: c.idler.radius, UPPER_ROLLER: c.upper_roller.radius}
    radii.update({k: c.lower_rollers.radius for k in LOWER_ROLLERS})
    fig, ax = new_figure(1, 1, height=4.6, width=10.0)
    a = ax[0, 0]
    xs, ys = [], []
    gap = 1.0                                            # m between the frames drawn one above the other
    for k, i in enumerate(idx):
        off = (len(idx) - 1 - k) * gap
        x, y = d.bodies["x"][i, li], d.bodies["y"][i, li]
        xs.append(x)
        ys.append(y)
        a.plot(np.append(x, x[0]), np.append(y, y[0]) + off, "-o", ms=1.5, lw=0.8, color="0.3")
        a.plot(x[j], y[j] + off, "o", color="tab:red", ms=5,
               label=f"link {ctx.link}" if k == 0 else None)
        for body, r in radii.items():
            bi = d.body_index(body)
            a.add_patch(Circle((d.bodies["x"][i, bi], d.bodies["y"][i, bi] + off), r, fill=False, color="tab:blue",
                               lw=0.7))
        a.axhline(off, color="tab:brown", lw=0.8)
        a.text(float(np.min(x)) - 0.1, off + 0.35, f"t = {ctx.t[i]:.2f} s", fontsize=8, ha="right")
    a.set_aspect("equal")
    a.set_ylabel("y (m); frames offset by 1 m, ground line under each")
    a.set_xlabel("x (m), ground frame")
    a.legend(loc="upper right", fontsize=7)
    fig.suptitle("Fig. 3 analogue: track shape (link centres of mass, wheels) at five instants")
    name = save(fig, ctx, "fig03_track_shape.png")
    return Figure("3", name, "Track shape", f"Centres of mass of the {numbering.n_links} links joined in chain order, "
                  "wheels as circles (sprocket pitch circle, idler and roller treads), ground line; link "
                  f"{ctx.link} in red.", {"t": ctx.t[idx], "x": np.array(xs), "y": np.array(ys)})


def fig04_joint_force(ctx: Context) -> Figure:
    other = ctx.numbering.previous_link(ctx.link)
    fx, fy = ctx.data.joint_force_on(ctx.link, other)
    fig, ax = new_figure(2, 1, sharex=True)
    ax[0, 0].plot(ctx.t, fx / 1e3, "k", lw=0.8)
    ax[1, 0].plot(ctx.t, fy / 1e3, "k", lw=0.8)
    _time_axes(ctx, ax[:, 0], ["horizontal F_x (kN)", "vertical F_y (kN)"])
    fig.suptitle(f"Fig. 4 analogue: joint force on link {ctx.link} from link {other}, in link {ctx.link}'s frame")
    name = save(fig, ctx, "fig04_joint_force.png")
    return Figure("4", name, f"Joint force between links {ctx.link} and {other}",
                  f"Reaction of the pin joining links {other} and {ctx.link}, acting on link {ctx.link}, rotated "
                  f"into link {ctx.link}'s frame (/track/joint_forces, /track/body_states theta).",
                  {"t": ctx.t, "fx": fx, "fy": fy, "other": np.array(other)})


def fig05_07_kinematics(ctx: Context) -> list[Figure]:
    b = ctx.data.body(ctx.link)
    out = []
    fig, ax = new_figure(2, 1, sharex=True)
    ax[0, 0].plot(ctx.t, b["ax"], "k", lw=0.6)
    ax[1, 0].plot(ctx.t, b["ay"], "k", lw=0.6)
    _time_axes(ctx, ax[:, 0], ["a_x (m/s$^2$)", "a_y (m/s$^2$)"])
    fig.suptitle(f"Fig. 5 analogue: horizontal and vertical acceleration of link {ctx.link} (ground frame)")
    out.append(Figure("5", save(fig, ctx, "fig05_link_acceleration.png"), f"Acceleration of link {ctx.link}",
                      "Centre-of-mass acceleration, ground frame (/track/body_states ax, ay).",
                      {"t": ctx.t, "ax": b["ax"], "ay": b["ay"]}))
    for num, key, lab, file in (
            ("6", "alpha", "angular acceleration (rad/s$^2$)", "fig06_link_angular_acceleration.png"),
            ("7", "omega", "angular velocity (rad/s)", "fig07_link_angular_velocity.png")):
        fig, ax = new_figure(1, 1)
        ax[0, 0].plot(ctx.t, b[key], "k", lw=0.6)
        _time_axes(ctx, ax[:, 0], [lab])
        what = "Angular acceleration" if key == "alpha" else "Angular velocity"
        fig.suptitle(f"Fig. {num} analogue: {what.lower()} of link {ctx.link}")
        out.append(Figure(num, save(fig, ctx, file), f"{what} of link {ctx.link}",
                          f"/track/body_states {key} of link {ctx.link}.", {"t": ctx.t, key: b[key]}))
    return out


def fig09_sprocket(ctx: Context) -> Figure:
    f = ctx.data.contact_sum(ctx.link, [SPROCKET])
    fig, ax = new_figure(1, 1)
    ax[0, 0].plot(ctx.t, f / 1e3, "k", lw=0.8)
    _time_axes(ctx, ax[:, 0], ["normal force (kN)"])
    fig.suptitle(f"Fig. 9 analogue: sprocket normal contact force on link {ctx.link}")
    name = save(fig, ctx, "fig09_sprocket_force.png")
    return Figure("9", name, "Sprocket contact force", f"Sum of the normal forces of every sprocket contact on link "
                  f"{ctx.link} (its bushing and pin; /track/contacts partner {SPROCKET}).", {"t": ctx.t, "force": f})


def fig10_roller_idler(ctx: Context) -> Figure:
    fr = ctx.data.contact_sum(ctx.link, ROLLERS)
    fi = ctx.data.contact_sum(ctx.link, [IDLER])
    inst = ctx.rec.instant
    fig, ax = new_figure(1, 1, height=3.6)
    a = ax[0, 0]
    a.plot(ctx.t, fr / 1e3, "k", lw=0.8, label=f"rollers ({_ids(ROLLERS)})")
    a.plot(ctx.t, fi / 1e3, "tab:orange", lw=0.8, label=f"idler ({IDLER})")
    a.axvline(inst.t, color="tab:red", ls="--", lw=1, label=f"max roller force, t = {inst.t:.3f} s")
    _time_axes(ctx, ax[:, 0], ["normal force (kN)"], legend_first=False)
    a.legend(loc="upper left", fontsize=7)
    fig.suptitle(f"Fig. 10 analogue: roller and idler normal contact forces on link {ctx.link}")
    name = save(fig, ctx, "fig10_roller_idler_force.png")
    return Figure("10", name, "Roller and idler contact forces",
                  f"Normal force of the lower and upper rollers and of the idler on link {ctx.link}'s running surface "
                  f"(/track/contacts partners {_ids(ROLLERS)} and {IDLER}). The dashed line is the instant of the "
                  "static analysis.",
                  {"t": ctx.t, "roller": fr, "idler": fi})


def fig11_ground(ctx: Context) -> Figure:
    gx = ctx.cfg.link.mesh.grouser_tips[:, 0]
    g = ctx.data.ground_forces(ctx.link, gx)
    fig, ax = new_figure(3, 1, height=2.2, sharex=True)
    for k in range(3):
        ax[k, 0].plot(ctx.t, g[:, k] / 1e3, "k", lw=0.8)
    _time_axes(ctx, ax[:, 0], [f"grouser {k + 1}, x = {gx[k] * 1e3:+.0f} mm\n(kN)" for k in range(3)])
    fig.suptitle(f"Fig. 11 analogue: the three ground contact forces on link {ctx.link}")
    name = save(fig, ctx, "fig11_ground_forces.png")
    return Figure("11", name, "Ground contact forces", f"Normal force at each grouser tip of link {ctx.link} "
                  f"(/track/contacts partner {GROUND}; a contact between two tips, a stone's, shared "
                  "between them as the FE loads share it).", {"t": ctx.t, "forces": g})


def _stress(ctx: Context) -> tuple[dict, str]:
    """The report link's monitored-element stress history: the bag's if it has it, else recomputed."""
    from track_twin.report.data import ReportInputError

    d = ctx.data
    try:
        return d.stress_at(ctx.link, ctx.element), "/track/link_stress (the bag)"
    except ReportInputError:
        from track_twin.report.recompute import stress_measures

        s6 = ctx.rec.link_total[:, ctx.mon]
        cols = dict(zip(("sxx", "syy", "szz", "sxy", "syz", "szx"), s6.T))
        cols.update(stress_measures(s6))
        return cols, "recomputed from the bag's state topics (link not monitored in the bag)"


def fig17_20_stresses(ctx: Context) -> list[Figure]:
    s, src = _stress(ctx)
    where = f"element {ctx.element} ({ctx.element_name}) of link {ctx.link}"
    specs = (
        ("17", "fig17_normal_stresses.png", "Dynamic normal stresses", ("sxx", "syy", "szz"),
         (r"$\sigma_x$", r"$\sigma_y$", r"$\sigma_z$")),
        ("18", "fig18_shear_stresses.png", "Dynamic shear stresses", ("sxy", "syz", "szx"),
         (r"$\tau_{xy}$", r"$\tau_{yz}$", r"$\tau_{zx}$")),
        ("19", "fig19_principal_stresses.png", "Dynamic maximum and minimum principal stresses", ("s1", "s3"),
         (r"$\sigma_1$ (max)", r"$\sigma_3$ (min)")),
        ("20", "fig20_tau_max.png", "Dynamic maximum shear stress", ("tau_max",), (r"$\tau_{max}$",)),
    )
    out = []
    for num, file, title, keys, labels in specs:
        fig, ax = new_figure(1, 1, height=3.6)
        a = ax[0, 0]
        for k, lab in zip(keys, labels):
            a.plot(ctx.t, s[k] * MPA, lw=0.8, label=lab)
        _time_axes(ctx, ax[:, 0], ["stress (MPa)"], legend_first=False)
        a.legend(loc="upper left", fontsize=8)
        fig.suptitle(f"Fig. {num} analogue: {title.lower()} at {where}")
        out.append(Figure(num, save(fig, ctx, file), title, f"{title} at {where}, link frame (x along the "
                          f"pitch, y up, z across the track); from {src}.",
                          {"t": ctx.t, **{k: np.asarray(s[k]) for k in keys}}))
    return out


def fig21_22_groups(ctx: Context) -> list[Figure]:
    li, m = ctx.rec.link_index(ctx.link), ctx.mon
    vm = {g: ctx.rec.vm[g][:, li, m] for g in ctx.rec.vm}
    out = []
    where = f"element {ctx.element} ({ctx.element_name}) of link {ctx.link}"
    for num, file, groups, labels in (
            ("21", "fig21_groups_contact.png", ("roller", "ground"), ("(a) roller contact", "(b) ground contact")),
            ("22", "fig22_groups_other.png", ("joint", "sprocket", "centrifugal", "inertia"),
             ("(a) joint reactions", "(b) sprocket driving force", "(c) centrifugal inertia",
              "(d) rigid-body acceleration inertia (zero by construction, see text)"))):
        fig, ax = new_figure(len(groups), 1, height=2.3, sharex=True)
        for k, (g, lab) in enumerate(zip(groups, labels)):
            ax[k, 0].plot(ctx.t, vm[g] * MPA, "k", lw=0.8)
            ax[k, 0].set_title(lab, fontsize=9, loc="left")
        _time_axes(ctx, ax[:, 0], ["von Mises (MPa)"] * len(groups))
        fig.suptitle(f"Fig. {num} analogue: von Mises at {where}, each force group alone")
        out.append(Figure(num, save(fig, ctx, file), "Separate effects of the force groups",
                          f"Dynamic von Mises stress at {where} from each force group alone (its own modal filters, "
                          "inertia relief); recomputed from the bag's state topics.",
                          {"t": ctx.t, **{g: vm[g] for g in groups}}))
    return out


def figF1_damage(ctx: Context) -> Figure:
    res = ctx.fatigue
    links = sorted({r.link for r in res.rows})
    names = list(dict.fromkeys(r.name for r in res.rows))
    D = np.zeros((len(names), len(links)))
    D0 = np.zeros_like(D)
    R = np.zeros_like(D)
    for r in res.rows:
        i, j = names.index(r.name), links.index(r.link)
        D[i, j], D0[i, j], R[i, j] = r.damage, r.damage_no_cutoff, r.max_range
    fig, ax = new_figure(2, 1, height=3.0, width=10.0, sharex=True)
    w = 0.8 / len(names)
    x = np.arange(len(links))
    for i, nm in enumerate(names):
        ax[0, 0].bar(x + (i - (len(names) - 1) / 2) * w, np.where(D[i] > 0, D[i], np.nan), w, label=f"{nm}")
        ax[0, 0].plot(x + (i - (len(names) - 1) / 2) * w, D0[i], "_", ms=6, color=f"C{i}")
        ax[1, 0].bar(x + (i - (len(names) - 1) / 2) * w, R[i] * MPA, w, label=nm)
    a = ax[0, 0]
    a.set_yscale("log")
    a.set_ylabel("damage per revolution")
    a.set_title("(a) Miner sum per revolution: bars with the cut-off (absent = no damage), dashes without it",
                fontsize=9, loc="left")
    a.legend(fontsize=7, ncol=3)
    a.grid(alpha=0.3, which="both")
    a = ax[1, 0]
    c = res.curve
    a.axhline(c.cutoff_range * MPA, color="r", ls="--", lw=1, label=f"cut-off {c.cutoff_range * MPA:.1f} MPa")
    a.axhline(c.knee_range * MPA, color="r", ls=":", lw=1, label=f"CA fatigue limit {c.knee_range * MPA:.1f} MPa")
    a.set_ylabel("largest effective\nrange (MPa)")
    a.set_xticks(x, [str(k) for k in links], fontsize=6)
    a.set_xlabel("track link")
    a.set_title("(b) largest effective stress range per revolution", fontsize=9, loc="left")
    a.legend(fontsize=7, ncol=2)
    a.grid(alpha=0.3)
    fig.suptitle(f"Fig. F1 (beyond the paper): fatigue damage per track revolution, {c.name}")
    name = save(fig, ctx, "figF1_fatigue_damage.png")
    return Figure("F1", name, "Fatigue damage per link", "Rainflow/Miner damage per track revolution of each "
                  "monitored element of each link (the bag's stresses, signed equivalent stress as configured), and "
                  "the largest effective stress range against the S-N curve's limits.",
                  {"links": np.array(links), "damage": D, "damage_no_cutoff": D0, "max_range": R})


TIME_FIGURES = (fig02_displacement, fig03_track_shape, fig04_joint_force, fig05_07_kinematics, fig09_sprocket,
                fig10_roller_idler, fig11_ground, fig17_20_stresses, fig21_22_groups, figF1_damage)

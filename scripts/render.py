#!/usr/bin/python3
"""Renderer behind `shellspace render DIR` (apps/commands/render.cc runs it).

Reads the side files the command wrote, DIR/dissipation.json (step sums, scale,
kind) and DIR/dissipation.csv (per-face values of every step), plus the geometry
file it passes (--geometry: faces and the shapes' positions), and writes

  --strip PNG  the shapes side by side in one common view, coloured by local
               dissipation of the step that ends at the shape (shape 0: neutral
               grey), one shared colour scale with a colour bar;
  --plot PNG   per-step dissipation as stacked bars, membrane (light) and bending
               (dark), as in Fig. 3 of the paper;
  --html FILE  (optional) one self-contained HTML view: three.js (Debian's
               libjs-three, inlined), a slider over the shapes, the same colours.

With --operation FILE (DIR/render.json of transport, combine, holonomy, triangle or
modes, written by the command) it draws instead the panels that file lists, in rows
(wrapped at MAX_COLUMNS), each grey or coloured by its per-face values on a shared
scale (one colour bar per scale), as --strip, and the kind's plot as --plot.

View: principal axes of the first shape; the camera looks along the smallest axis
(from the side most face normals point to), the model's +y up where it lies mostly
in the view plane (else the middle axis), turned by VIEW_ELEVATION_DEGREES and
VIEW_AZIMUTH_DEGREES (or --elevation, --azimuth) so relief shows; orthographic; the same frame and limits for every
shape. Shading: Lambert, two-sided, multiplied onto the colour map.

Sizes: the strip is --width pixels wide, its height follows from the layout; the plot
is PLOT_SIZE pixels. Only Debian's python3-matplotlib (with numpy) is needed.
"""
import argparse
import base64
import json
import math
import os
import re
import sys

try:
    import numpy as np
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib import cm, colors
except ImportError as error:  # pragma: no cover - depends on the machine
    sys.stderr.write("shellspace render: python3-matplotlib (with python3-numpy) is missing: %s "
                     "(Debian: apt-get install python3-matplotlib)\n" % error)
    sys.exit(3)

VIEW_ELEVATION_DEGREES = 25.0  # tilt about the screen x axis
VIEW_AZIMUTH_DEGREES = 20.0  # then about the screen y axis
DPI = 100
PLOT_SIZE = (1000, 500)
COLORMAP = "YlOrRd"
NEUTRAL = (0.78, 0.78, 0.80)
CLIP_PERCENTILE = 99.5  # colour scale top: this percentile of all values (bar says if clipped)
THREE_JS = os.environ.get("SHELLSPACE_THREE_JS", "/usr/share/javascript/three/three.min.js")
ORBIT_JS = os.path.join(os.path.dirname(THREE_JS), "examples/js/controls/OrbitControls.js")


def save(fig, path):
    """Writes the figure as PNG atomically (temporary file, then rename)."""
    tmp = path + ".tmp"
    fig.savefig(tmp, dpi=DPI, format="png")
    plt.close(fig)
    os.replace(tmp, path)


def fail(message):
    sys.stderr.write("shellspace render: %s\n" % message)
    sys.exit(2)


def load(folder, geometry_path):
    with open(os.path.join(folder, "dissipation.json")) as f:
        meta = json.load(f)
    with open(geometry_path) as f:
        geometry = json.load(f)
    faces = np.asarray(geometry["faces"], dtype=np.int64).reshape(-1, 3)
    shapes = [np.asarray(s, dtype=float).reshape(-1, 3) for s in geometry["shapes"]]
    table = np.loadtxt(os.path.join(folder, "dissipation.csv"), delimiter=",", skiprows=1, ndmin=2)
    num_steps = len(shapes) - 1
    if table.shape != (num_steps * len(faces), 6):
        fail("dissipation.csv has %d rows, expected %d steps x %d faces" % (table.shape[0], num_steps, len(faces)))
    # Columns step, face, area, membrane, bending, total; rows step-major, face order.
    table = table.reshape(num_steps, len(faces), 6)
    return meta, faces, shapes, table


def view_frame(points, faces, up_axis="auto", elevation=None, azimuth=None):
    """Rotation (rows = screen x, y, towards viewer) and centre of the common view."""
    centre = points.mean(axis=0)
    _, vectors = np.linalg.eigh(np.cov((points - centre).T))
    e1, e2, e3 = vectors[:, 2], vectors[:, 1], vectors[:, 0]  # largest .. smallest
    tri = points[faces]
    normal_sum = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).sum(axis=0)
    if normal_sum @ e3 < 0:
        e3 = -e3
    # Screen up: the chosen model axis (--up; auto: +y, the usual convention of mesh
    # files) where it lies mostly in the view plane, else the middle principal axis.
    axis = np.zeros(3)
    name = "+y" if up_axis == "auto" else up_axis
    axis["xyz".index(name[-1])] = -1.0 if name[0] == "-" else 1.0
    up = axis - (axis @ e3) * e3
    if np.linalg.norm(up) > 0.5:
        e2 = up / np.linalg.norm(up)
    e1 = np.cross(e2, e3)  # right-handed: screen x, y, towards the viewer
    t = math.radians(VIEW_ELEVATION_DEGREES if elevation is None else elevation)
    a = math.radians(VIEW_AZIMUTH_DEGREES if azimuth is None else azimuth)
    elevation = np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    azimuth = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    return azimuth @ elevation @ np.stack([e1, e2, e3]), centre


def face_values(meta, table, quantity, density):
    column = {"membrane": 3, "bending": 4, "total": 5}[quantity]
    values = table[:, :, column].copy()
    if density:
        values /= table[:, :, 2]
    return values


def colour_scale(values):
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 1.0, False
    top = float(np.percentile(finite, CLIP_PERCENTILE))
    if not top > 0:
        top = float(finite.max()) if finite.max() > 0 else 1.0
    return top, bool(finite.max() > top * (1 + 1e-12))


def shaded_colours(rgb, normals, light):
    shade = 0.35 + 0.65 * np.abs(normals @ light)
    return np.clip(rgb * shade[:, None], 0, 1)


def legend_label(meta, quantity, density):
    scale = "rate $K^2 W$" if meta["kind"] in ("interpolation", "spline") else "$W[s_{k-1}, s_k]$"
    per = "per undeformed area" if density else "per face"
    return "local dissipation %s (%s), %s" % (scale, quantity, per)


def panel_title(meta, k, n):
    if meta["kind"] in ("interpolation", "spline"):
        return "$s_{%d}$  (t = %.3g)" % (k, k / (n - 1))
    return "$s_{%d}$" % k


LIGHT = np.array([0.25, 0.45, 1.0]) / np.linalg.norm([0.25, 0.45, 1.0])


def draw_mesh(ax, v, faces, rgb):
    """Draws the projected triangles of view coordinates v, far first (painter's order),
    shaded (Lambert, two-sided) onto the colours rgb (one a face)."""
    tri = v[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    rgb = shaded_colours(rgb, normals, LIGHT)
    order = np.argsort(tri[:, :, 2].mean(axis=1))
    small = len(faces) <= 4000
    poly = PolyCollection(tri[order, :, :2], facecolors=rgb[order],
                          edgecolors=(0, 0, 0, 0.25) if small else rgb[order],
                          linewidths=0.3 if small else 0.15, antialiaseds=True)
    ax.add_collection(poly)


def common_view(shapes, faces, view):
    """The view frame of the first shape and the padded common limits of all shapes."""
    rotation, centre = view_frame(shapes[0], faces, *view)
    views = [(s - centre) @ rotation.T for s in shapes]
    lo = np.min([v.min(axis=0) for v in views], axis=0)
    hi = np.max([v.max(axis=0) for v in views], axis=0)
    span = np.maximum(hi - lo, 1e-12)
    pad = 0.04 * span[:2].max()
    lo[:2] -= pad
    hi[:2] += pad
    return rotation, centre, views, lo, hi


def render_strip(path, meta, faces, shapes, values, quantity, density, width, view):
    rotation, centre, views, lo, hi = common_view(shapes, faces, view)
    span = hi - lo
    n = len(shapes)
    rows = int(math.ceil(n / 7.0))
    cols = int(math.ceil(n / float(rows)))
    aspect = min(max(span[1] / span[0], 0.25), 2.0)
    panel_w = width / cols
    title_h, bar_h = 34, 120
    panel_h = panel_w * aspect
    height = int(round(rows * (panel_h + title_h) + bar_h))
    fig = plt.figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    top, clipped = colour_scale(values)
    norm = colors.Normalize(0.0, top)
    cmap = plt.get_cmap(COLORMAP)
    for k, v in enumerate(views):
        r, c = divmod(k, cols)
        y0 = height - (r + 1) * (panel_h + title_h)
        ax = fig.add_axes([c * panel_w / width, y0 / height, panel_w / width, panel_h / height])
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
        ax.axis("off")
        if k == 0:
            rgb = np.tile(NEUTRAL, (len(faces), 1))
        else:
            vals = np.nan_to_num(values[k - 1], nan=top, posinf=top)
            rgb = cmap(norm(vals))[:, :3]
        draw_mesh(ax, v, faces, rgb)
        fig.text((c + 0.5) * panel_w / width, (y0 + panel_h + 6) / height, panel_title(meta, k, n),
                 ha="center", va="bottom", fontsize=12)
    bar = fig.add_axes([0.2, 70.0 / height, 0.6, 16.0 / height])
    mappable = cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(mappable, cax=bar, orientation="horizontal", extend="max" if clipped else "neither")
    cb.set_label(legend_label(meta, quantity, density) + ("; $s_0$: no step (grey)"), fontsize=10)
    cb.ax.tick_params(labelsize=9)
    save(fig, path)
    return rotation, centre, norm, cmap


def render_plot(path, meta):
    steps = meta["steps"]
    k = np.array([s["step"] for s in steps])
    membrane = np.array([s["membrane"] for s in steps])
    bending = np.array([s["bending"] for s in steps])
    spline = meta["kind"] == "spline"
    fig = plt.figure(figsize=(PLOT_SIZE[0] * (2 if spline else 1) / DPI, PLOT_SIZE[1] / DPI), dpi=DPI)
    ax = fig.add_axes([0.05, 0.14, 0.42, 0.74] if spline else [0.1, 0.14, 0.86, 0.74])
    ax.bar(k, membrane, color="#c8c8c8", edgecolor="#555555", linewidth=0.6, label="membrane")
    ax.bar(k, bending, bottom=membrane, color="#505050", edgecolor="#222222", linewidth=0.6, label="bending")
    ax.set_xticks(k)
    ax.set_xlabel("step k  ($s_{k-1} \\to s_k$)")
    rate = meta["kind"] in ("interpolation", "spline")
    what = "dissipation rate $K^2 W[s_{k-1}, s_k]$" if rate else "$W[s_{k-1}, s_k]$"
    ax.set_ylabel(what)
    ax.set_title("Dissipation per step (%s, %d steps)" % (meta["kind"], len(steps)))
    ax.set_ylim(0, 1.2 * max(float(np.max(membrane + bending)), 1e-300))
    ax.legend(loc="upper right", fontsize=9, ncol=2)
    ax.grid(axis="y", alpha=0.3)
    if spline:
        # The squared acceleration 4 K^4 W[s_k, s~_k] at each shape (0 at an open spline's ends).
        acceleration = np.array(meta["acceleration"], dtype=float)
        bx = fig.add_axes([0.56, 0.14, 0.42, 0.74])
        shapes = np.arange(len(acceleration))
        bx.bar(shapes, acceleration, color="#7a9cc6", edgecolor="#2a4a76", linewidth=0.6)
        bx.set_xticks(shapes)
        bx.set_xlabel("shape k")
        bx.set_ylabel("squared acceleration $4 K^4 W[s_k, \\tilde s_k]$")
        bx.set_title("Acceleration per shape")
        bx.set_ylim(0, 1.2 * max(float(np.max(acceleration)) if len(acceleration) else 0.0, 1e-300))
        bx.grid(axis="y", alpha=0.3)
    save(fig, path)


# ---------------------------------------------------------------- operations
# transport, combine, holonomy, triangle, modes: render.json (written by the command)
# lists panels in rows, each a shape and optionally per-face values on a named scale.

SCALE_COLORMAPS = ["YlOrRd", "PuBu", "Greens"]
MAX_COLUMNS = 7


def render_panels(path, op, faces, shapes, width, view):
    panels = op["panels"]
    used = [s for s in dict.fromkeys(p["scale"] for p in panels) if s is not None]
    scales = {}
    for i, name in enumerate(used):
        vals = np.concatenate([np.asarray(p["values"], dtype=float) for p in panels if p["scale"] == name])
        top, clipped = colour_scale(vals)
        scales[name] = (colors.Normalize(0.0, top), plt.get_cmap(SCALE_COLORMAPS[i % len(SCALE_COLORMAPS)]), clipped)
    drawn = sorted(set(p["index"] for p in panels))
    rotation, centre, views, lo, hi = common_view([shapes[i] for i in drawn], faces, view)
    views = dict(zip(drawn, views))
    span = hi - lo
    # Rows of panels, each logical row wrapped at MAX_COLUMNS.
    lines = []
    for row in sorted(set(p["row"] for p in panels)):
        items = [p for p in panels if p["row"] == row]
        lines += [items[i:i + MAX_COLUMNS] for i in range(0, len(items), MAX_COLUMNS)]
    cols = max(len(line) for line in lines)
    aspect = min(max(span[1] / span[0], 0.25), 2.0)
    panel_w = width / cols
    title_h, bar_h = 30, 60 * len(used) + 20
    panel_h = panel_w * aspect
    height = int(round(len(lines) * (panel_h + title_h) + bar_h))
    fig = plt.figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    for r, line in enumerate(lines):
        y0 = height - (r + 1) * (panel_h + title_h)
        for c, p in enumerate(line):
            ax = fig.add_axes([c * panel_w / width, y0 / height, panel_w / width, panel_h / height])
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            ax.set_aspect("equal", adjustable="box")
            ax.axis("off")
            if p["scale"] is None:
                rgb = np.tile(NEUTRAL, (len(faces), 1))
            else:
                norm, cmap, _ = scales[p["scale"]]
                vals = np.asarray(p["values"], dtype=float)
                rgb = cmap(norm(np.nan_to_num(vals, nan=norm.vmax, posinf=norm.vmax)))[:, :3]
            draw_mesh(ax, views[p["index"]], faces, rgb)
            fig.text((c + 0.5) * panel_w / width, (y0 + panel_h + 4) / height, p["title"], ha="center",
                     va="bottom", fontsize=10 if cols > 5 else 12)
    for i, name in enumerate(used):
        norm, cmap, clipped = scales[name]
        bar = fig.add_axes([0.2, (bar_h - 28 - 60 * i) / height, 0.6, 12.0 / height])
        cb = fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), cax=bar, orientation="horizontal",
                          extend="max" if clipped else "neither")
        cb.set_label(op["scales"][name], fontsize=9)
        cb.ax.tick_params(labelsize=8)
    save(fig, path)


def check_value(op, name):
    for c in op["checks"]:
        if c["name"] == name:
            return c["computed"]
    fail("render.json has no check %s" % name)


def stacked_bars(ax, x, splits, labels=True):
    membrane = np.array([s["membrane"] for s in splits])
    bending = np.array([s["bending"] for s in splits])
    ax.bar(x, membrane, color="#c8c8c8", edgecolor="#555555", linewidth=0.6, label="membrane" if labels else None)
    ax.bar(x, bending, bottom=membrane, color="#505050", edgecolor="#222222", linewidth=0.6,
           label="bending" if labels else None)
    return membrane + bending


def render_operation_plot(path, op):
    kind = op["kind"]
    plot = op["plot"]
    wide = kind == "modes" and plot.get("steps")
    fig = plt.figure(figsize=(PLOT_SIZE[0] * (2 if wide else 1) / DPI, PLOT_SIZE[1] / DPI), dpi=DPI)
    ax = fig.add_axes([0.05, 0.14, 0.42, 0.74] if wide else [0.1, 0.14, 0.86, 0.74])
    if kind == "transport":
        splits = [{n: check_value(op, "%s.%s" % (which, n)) for n in ("membrane", "bending")}
                  for which in ("variation_energy", "transported_energy")]
        stacked_bars(ax, [0, 1], splits)
        ax.set_xticks([0, 1])
        ax.set_xticklabels(["before: W[s_0, variation]", "after: W[s_N, transported]"])
        ax.set_ylabel("energy of the variation")
        ax.set_title("The variation before and after transport (membrane light, bending dark)")
        ax.legend(loc="upper right", fontsize=9)
    elif kind == "combine":
        names = [c["name"].split(".")[1] for c in op["checks"]]
        ax.bar(range(len(names)), [c["computed"] for c in op["checks"]], color="#7a9cc6", edgecolor="#2a4a76")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(["%s - %s" % (n[0], n[1]) for n in names])
        ax.set_ylabel("max distance per vertex (after rigid alignment)")
        ax.set_title("How far the three combinations lie apart (holonomy)")
    elif kind == "holonomy":
        values = [check_value(op, "variation_l2"), check_value(op, "holonomy_l2")]
        ax.bar([0, 1], values, color=["#c8c8c8", "#b03030"], edgecolor="#333333")
        ax.set_xticks([0, 1])
        ax.set_xticklabels(["|variation - V0| (L2(V0))", "|return - start| (L2(V0))"])
        ax.set_title("Holonomy: relative %.3g" % (values[1] / values[0]))
    elif kind == "triangle":
        points = plot["points"]
        x = np.arange(len(points))
        d = np.array([p["distance"] for p in points])
        flat = np.array([p["flat"] for p in points])
        ax.plot(x, d, "o-", color="#b03030", label="d(M, P_t), geodesic")
        ax.plot(x, flat, "s--", color="#404040", label="flat comparison triangle (Stewart)")
        ax.set_xticks(x)
        ax.set_xticklabels(["e%d t=%.2g" % (p["edge"], p["t"]) for p in points], rotation=45, fontsize=8)
        farther = int(np.sum(d > flat))
        ax.set_title("Distances from the barycenter: %d of %d edge points farther than flat" % (farther, len(points)))
        ax.set_ylabel("distance")
        ax.legend(loc="best", fontsize=9)
    elif kind == "modes":
        values = plot["eigenvalues"]
        bar_colours = ["#b03030" if i == plot.get("shot_mode") else "#7a9cc6" for i in range(len(values))]
        ax.bar(range(len(values)), values, color=bar_colours, edgecolor="#2a4a76")
        ax.set_xticks(range(len(values)))
        ax.set_xlabel("non-trivial mode (red: the one shot along)")
        ax.set_ylabel("eigenvalue lambda")
        ax.set_title("Metric eigenvalues")
        if wide:
            bx = fig.add_axes([0.56, 0.14, 0.42, 0.74])
            k = np.arange(1, len(plot["steps"]) + 1)
            totals = stacked_bars(bx, k, plot["steps"])
            bx.axhline(plot["expected_step_energy"], color="#b03030", linewidth=1, label="lambda |v|^2 / K^2")
            bx.set_xticks(k)
            bx.set_xlabel("step k  (s_{k-1} -> s_k)")
            bx.set_ylabel("W[s_{k-1}, s_k]")
            bx.set_ylim(0, 1.25 * max(float(totals.max()), 1e-300))
            bx.set_title("Dissipation between consecutive shapes of the shot")
            bx.legend(loc="upper right", fontsize=9, ncol=3)
            bx.grid(axis="y", alpha=0.3)
    ax.grid(axis="y", alpha=0.3)
    save(fig, path)


def write_html(path, meta, faces, shapes, values, rotation, centre, norm, cmap, quantity, density):
    for js in (THREE_JS, ORBIT_JS):
        if not os.path.exists(js):
            fail("%s is missing (Debian: apt-get install libjs-three; or set SHELLSPACE_THREE_JS)" % js)
    with open(THREE_JS) as f:
        three = f.read()
    with open(ORBIT_JS) as f:
        orbit = f.read()
    views = [((s - centre) @ rotation.T).astype(np.float32) for s in shapes]
    colours = [np.tile(np.array(NEUTRAL) * 255, (len(faces), 1)).astype(np.uint8)]
    top = norm.vmax
    for v in values:
        vals = np.nan_to_num(v, nan=top, posinf=top)
        colours.append((cmap(norm(vals))[:, :3] * 255).round().astype(np.uint8))
    b64 = lambda a: base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")
    lut = [colors.to_hex(cmap(x)) for x in np.linspace(0, 1, 16)]
    titles = [panel_title(meta, k, len(shapes)).replace("$", "").replace("{", "").replace("}", "")
              for k in range(len(shapes))]
    step_text = ["no step"] + ["step total %.6g (membrane %.6g, bending %.6g)" % (s["total"], s["membrane"], s["bending"])
                               for s in meta["steps"]]
    data = {
        "faces": b64(faces.astype(np.uint32)),
        "numFaces": int(len(faces)),
        "numVertices": int(len(shapes[0])),
        "positions": [b64(v) for v in views],
        "colours": [b64(c) for c in colours],
        "titles": titles,
        "stepText": step_text,
        "lut": lut,
        "vmax": float(top),
        "label": legend_label(meta, quantity, density).replace("$", ""),
    }
    parts = {"@THREE@": three, "@ORBIT@": orbit, "@DATA@": json.dumps(data)}
    html = re.sub("@THREE@|@ORBIT@|@DATA@", lambda m: parts[m.group(0)], HTML_TEMPLATE)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(html)
    os.replace(tmp, path)


HTML_TEMPLATE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>shellspace view</title>
<style>
body { margin: 0; overflow: hidden; font-family: sans-serif; background: #ffffff; }
canvas { display: block; }
#bar { position: absolute; left: 0; right: 0; bottom: 0; padding: 8px 16px; background: rgba(255,255,255,0.9); }
#slider { width: 60%; vertical-align: middle; }
#legend { display: inline-block; width: 220px; height: 14px; vertical-align: middle; border: 1px solid #888; }
#status { color: #a00; }
</style></head><body>
<div id="view"></div>
<div id="bar">
 <input type="range" id="slider" min="0" value="0" step="1">
 <span id="title"></span> <span id="steptext"></span><br>
 <span>0</span> <span id="legend"></span> <span id="vmax"></span> <span id="label"></span>
 <span id="status"></span>
</div>
<script>@THREE@</script>
<script>@ORBIT@</script>
<script>
var DATA = @DATA@;
function decode(b64, Type) {
  var s = atob(b64), bytes = new Uint8Array(s.length);
  for (var i = 0; i < s.length; ++i) bytes[i] = s.charCodeAt(i);
  return new Type(bytes.buffer);
}
var status = document.getElementById('status');
try {
  var faces = decode(DATA.faces, Uint32Array);
  var positions = DATA.positions.map(function (p) { return decode(p, Float32Array); });
  var colours = DATA.colours.map(function (c) { return decode(c, Uint8Array); });
  var n = DATA.numFaces;
  var renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(0xffffff, 1);
  document.getElementById('view').appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.add(new THREE.AmbientLight(0xffffff, 0.35));
  var sun = new THREE.DirectionalLight(0xffffff, 0.75);
  sun.position.set(0.25, 0.45, 1.0);
  scene.add(sun);
  var geometry = new THREE.BufferGeometry();
  var pos = new Float32Array(9 * n), col = new Float32Array(9 * n);
  geometry.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(col, 3));
  var material = new THREE.MeshLambertMaterial({ vertexColors: THREE.VertexColors, side: THREE.DoubleSide });
  var mesh = new THREE.Mesh(geometry, material);
  scene.add(mesh);
  // Common bounds of all shapes (the same view for every shape).
  var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  positions.forEach(function (p) {
    for (var i = 0; i < p.length; ++i) { var c = i % 3; lo[c] = Math.min(lo[c], p[i]); hi[c] = Math.max(hi[c], p[i]); }
  });
  var cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2, cz = (lo[2] + hi[2]) / 2;
  var half = 0.65 * Math.max(hi[0] - lo[0], hi[1] - lo[1]) + 1e-12, depth = 10 * (hi[2] - lo[2] + 2 * half);
  var aspect = window.innerWidth / window.innerHeight;
  var camera = new THREE.OrthographicCamera(-half * aspect, half * aspect, half, -half, -depth, depth);
  camera.position.set(cx, cy, cz + depth / 4);
  camera.lookAt(cx, cy, cz);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.set(cx, cy, cz);
  controls.update();
  function show(k) {
    var p = positions[k], c = colours[k];
    for (var f = 0; f < n; ++f) {
      for (var j = 0; j < 3; ++j) {
        var v = faces[3 * f + j];
        for (var d = 0; d < 3; ++d) {
          pos[9 * f + 3 * j + d] = p[3 * v + d];
          col[9 * f + 3 * j + d] = c[3 * f + d] / 255;
        }
      }
    }
    geometry.attributes.position.needsUpdate = true;
    geometry.attributes.color.needsUpdate = true;
    geometry.computeVertexNormals();  // non-indexed: flat face normals
    geometry.computeBoundingSphere();
    document.getElementById('title').textContent = DATA.titles[k];
    document.getElementById('steptext').textContent = DATA.stepText[k];
    renderer.render(scene, camera);
  }
  var slider = document.getElementById('slider');
  slider.max = positions.length - 1;
  slider.value = positions.length - 1;
  slider.addEventListener('input', function () { show(+slider.value); });
  controls.addEventListener('change', function () { renderer.render(scene, camera); });
  document.getElementById('legend').style.background = 'linear-gradient(to right,' + DATA.lut.join(',') + ')';
  document.getElementById('vmax').textContent = DATA.vmax.toPrecision(3);
  document.getElementById('label').textContent = DATA.label;
  window.addEventListener('resize', function () {
    var a = window.innerWidth / window.innerHeight;
    camera.left = -half * a; camera.right = half * a; camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
    renderer.render(scene, camera);
  });
  show(positions.length - 1);
  document.title = 'shellspace view: drawn';
} catch (e) {
  status.textContent = 'cannot draw: ' + e.message + ' (this view needs WebGL)';
  document.title = 'shellspace view: failed';
}
</script></body></html>
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir")
    parser.add_argument("--geometry", required=True)
    parser.add_argument("--strip", required=True)
    parser.add_argument("--plot", required=True)
    parser.add_argument("--html")
    parser.add_argument("--operation")
    parser.add_argument("--quantity", choices=["total", "membrane", "bending"], default="total")
    parser.add_argument("--density", action="store_true")
    parser.add_argument("--width", type=int, default=1600)
    parser.add_argument("--up", default="auto", choices=["auto", "+x", "-x", "+y", "-y", "+z", "-z"])
    parser.add_argument("--elevation", type=float)
    parser.add_argument("--azimuth", type=float)
    args = parser.parse_args()
    view = (args.up, args.elevation, args.azimuth)
    if args.operation:
        with open(args.operation) as f:
            op = json.load(f)
        with open(args.geometry) as f:
            geometry = json.load(f)
        faces = np.asarray(geometry["faces"], dtype=np.int64).reshape(-1, 3)
        shapes = [np.asarray(s, dtype=float).reshape(-1, 3) for s in geometry["shapes"]]
        render_panels(args.strip, op, faces, shapes, args.width, view)
        print("wrote %s" % args.strip)
        render_operation_plot(args.plot, op)
        print("wrote %s" % args.plot)
        return
    meta, faces, shapes, table = load(args.dir, args.geometry)
    values = face_values(meta, table, args.quantity, args.density)
    rotation, centre, norm, cmap = render_strip(args.strip, meta, faces, shapes, values, args.quantity, args.density,
                                                args.width, view)
    print("wrote %s" % args.strip)
    render_plot(args.plot, meta)
    print("wrote %s" % args.plot)
    if args.html:
        write_html(args.html, meta, faces, shapes, values, rotation, centre, norm, cmap, args.quantity, args.density)
        print("wrote %s" % args.html)


if __name__ == "__main__":
    main()

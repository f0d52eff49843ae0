// The 2-D robot view (cdprkit.gui.live.Robot2D): a static SVG (axes, frame, anchors) built
// once, and per frame a handful of attribute changes (cables, pulley wraps, platform,
// traces). Coordinates in metres come from the server (cdprkit.gui.views); y points up.
const NS = "http://www.w3.org/2000/svg";
const W = 420, H = 420, L = 58, T = 30, S = Math.min(W - L - 14, H - T - 44);

export default {
  template: `<svg :viewBox="'0 0 ' + w + ' ' + h" preserveAspectRatio="xMidYMid meet"
    style="width:100%;height:100%;font:13px sans-serif;background:#fff;contain:strict"></svg>`,
  props: { geometry: Object, final: Object },
  data() {
    return { w: W, h: H };
  },
  mounted() {
    this.build();
    if (this.final) this.draw(this.final.state, this.final.trace);
  },
  methods: {
    X(x) {
      return (L + ((x - this.geometry.x0) / this.geometry.span) * S).toFixed(1);
    },
    Y(y) {
      return (T + (1 - (y - this.geometry.y0) / this.geometry.span) * S).toFixed(1);
    },
    el(tag, attrs, parent) {
      const e = document.createElementNS(NS, tag);
      for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
      (parent || this.$el).appendChild(e);
      return e;
    },
    pts(list) {
      return list.map((p) => this.X(p[0]) + "," + this.Y(p[1])).join(" ");
    },
    build() {
      const g = this.geometry;
      this.$el.replaceChildren();
      this.traceRows = null;
      this.el("rect", { x: L, y: T, width: S, height: S, fill: "none", stroke: "#bbb" });
      for (let k = 0; k <= 4; k++) {
        const v = g.x0 + (g.span * k) / 4, w = g.y0 + (g.span * k) / 4;
        this.el("line", { x1: this.X(v), x2: this.X(v), y1: T + S, y2: T + S + 4, stroke: "#888" });
        this.el("text", { x: this.X(v), y: T + S + 16, "text-anchor": "middle", fill: "#444" })
          .textContent = v.toFixed(2);
        this.el("line", { x1: L - 4, x2: L, y1: this.Y(w), y2: this.Y(w), stroke: "#888" });
        this.el("text", { x: L - 6, y: +this.Y(w) + 4, "text-anchor": "end", fill: "#444" })
          .textContent = w.toFixed(2);
      }
      this.el("text", { x: L + S / 2, y: T + S + 32, "text-anchor": "middle" }).textContent = "x (m)";
      this.el("text", { x: 12, y: T + S / 2, transform: `rotate(-90 12 ${T + S / 2})`,
        "text-anchor": "middle" }).textContent = "y (m)";
      this.el("polyline", { points: this.pts(g.frame), fill: "none", stroke: "#555",
        "stroke-dasharray": "4 3" });
      this.title = this.el("text", { x: 4, y: 16, "font-size": 14 });
      this.el("text", { x: W - 4, y: 16, "text-anchor": "end", fill: "#2ca02c" }).textContent =
        "- - reference";
      this.el("text", { x: W - 96, y: 16, "text-anchor": "end", fill: "#ff7f0e" }).textContent =
        "— actual";
      const line = { fill: "none", "stroke-linejoin": "round" };
      // 1 px traces (up to 300 points each, repainted every frame): thin strokes take
      // the rasteriser's fast path
      this.ref = this.el("polyline", { ...line, stroke: "#2ca02c", "stroke-dasharray": "5 3",
        "stroke-width": 1 });
      this.act = this.el("polyline", { ...line, stroke: "#ff7f0e", "stroke-width": 1 });
      this.pulleys = (g.pulleys || []).map(() =>
        this.el("circle", { r: 0, fill: "none", stroke: "#999", "stroke-width": 1 }));
      this.arcs = (g.pulleys || []).map(() =>
        this.el("polyline", { ...line, "stroke-width": 3, "stroke-linecap": "round" }));
      this.cables = g.anchors.map(() => this.el("line", { "stroke-width": 3 }));
      for (const a of g.anchors) {
        this.el("rect", { x: +this.X(a[0]) - 4.5, y: +this.Y(a[1]) - 4.5, width: 9, height: 9,
          fill: "#333" });
      }
      this.platform = this.el("polygon", { fill: "rgba(17,17,17,0.15)", stroke: "#111",
        "stroke-width": 2 });
      if ((g.pulleys || []).length) this.buildInset();
      this.S = S / g.span;
    },
    buildInset() {
      // the first pulley magnified (its own world-coordinate viewBox, y up by a flip)
      const box = { x: L + S / 2 - 50, y: T + S - 110, width: 100, height: 100 };
      this.el("rect", { ...box, fill: "#fff", stroke: "#888" });
      this.el("text", { x: box.x + 50, y: box.y - 4, "text-anchor": "middle", "font-size": 11,
        fill: "#444" }).textContent = `pulley ${this.geometry.pulleys[0]} (zoom)`;
      this.inset = this.el("svg", { ...box, preserveAspectRatio: "xMidYMid meet" });
      const g = this.el("g", { transform: "scale(1,-1)" }, this.inset);
      const ns = { "vector-effect": "non-scaling-stroke", fill: "none" };
      this.insetCircle = this.el("circle", { ...ns, stroke: "#999", "stroke-width": 1 }, g);
      this.insetCable = this.el("line", { ...ns, "stroke-width": 2.5 }, g);
      this.insetArc = this.el("polyline", { ...ns, "stroke-width": 3.5 }, g);
    },
    drawInset(state) {
      const [cx, cy, r] = state.centres[0];
      if (!(r > 0)) return;
      this.inset.setAttribute("viewBox", `${cx - 3 * r} ${-(cy + 3 * r)} ${6 * r} ${6 * r}`);
      this.insetCircle.setAttribute("cx", cx);
      this.insetCircle.setAttribute("cy", cy);
      this.insetCircle.setAttribute("r", r);
      const c = state.cables[0];
      for (const [k, v] of [["x1", c[0]], ["y1", c[1]], ["x2", c[2]], ["y2", c[3]]]) {
        this.insetCable.setAttribute(k, v);
      }
      this.insetCable.setAttribute("stroke", state.colours[0]);
      this.insetArc.setAttribute("points", state.arcs[0].map((p) => p[0] + "," + p[1]).join(" "));
      this.insetArc.setAttribute("stroke", state.colours[0]);
    },
    // the reference and actual traces from rows [x_ref, y_ref, x, y]: the rows new since the
    // last frame appended to the polylines' point lists and the tip (the latest row, not
    // kept) moved, instead of re-writing 2 x 300 points; rebuilt when the rows were thinned
    // or reset (live.js then holds a new array)
    traces(rows, tip) {
      if (rows !== this.traceRows || rows.length < this.traceN) {
        this.ref.setAttribute("points", this.pts(rows));
        this.act.setAttribute("points", this.pts(rows.map((r) => [r[2], r[3]])));
        this.traceRows = rows;
        this.traceN = rows.length;
        this.tipShown = false;
      }
      const R = this.ref.points, A = this.act.points;
      const put = (list, x, y) => {
        const p = this.$el.createSVGPoint();
        p.x = +this.X(x);
        p.y = +this.Y(y);
        list.appendItem(p);
      };
      if (this.tipShown) {  // the old tip leaves; the rows that came after it take its place
        R.removeItem(R.numberOfItems - 1);
        A.removeItem(A.numberOfItems - 1);
        this.tipShown = false;
      }
      for (let i = this.traceN; i < rows.length; i++) {
        put(R, rows[i][0], rows[i][1]);
        put(A, rows[i][2], rows[i][3]);
      }
      this.traceN = rows.length;
      if (tip) {
        put(R, tip[0], tip[1]);
        put(A, tip[2], tip[3]);
        this.tipShown = true;
      }
    },
    draw(state, trace, tip) {
      if (!this.cables) return;
      this.title.textContent = state.title || "";
      state.cables.forEach((c, i) => {
        const e = this.cables[i];
        e.setAttribute("x1", this.X(c[0]));
        e.setAttribute("y1", this.Y(c[1]));
        e.setAttribute("x2", this.X(c[2]));
        e.setAttribute("y2", this.Y(c[3]));
        e.setAttribute("stroke", state.colours[i]);
      });
      if (state.arcs) {
        state.arcs.forEach((a, i) => {
          this.arcs[i].setAttribute("points", this.pts(a));
          this.arcs[i].setAttribute("stroke", state.colours[i]);
        });
        state.centres.forEach((c, i) => {
          const e = this.pulleys[i];
          e.setAttribute("cx", this.X(c[0]));
          e.setAttribute("cy", this.Y(c[1]));
          e.setAttribute("r", (c[2] * this.S).toFixed(2));
        });
        if (this.inset) this.drawInset(state);
      }
      this.platform.setAttribute("points", this.pts(state.platform));
      if (trace) this.traces(trace, tip);
    },
  },
};

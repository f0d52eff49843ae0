// The live time plots (cdprkit.gui.live.StripChart): stacked panels sharing the time axis,
// drawn on one canvas. A frame is one draw(): clear, then per panel its grid, tick labels,
// title and polylines, all from the rows live.js keeps. Nothing is parsed, merged or laid
// out per frame, which is what an ECharts setOption of the same rows spends its time on
// (docs/gui.md). The after-run plots stay ECharts (zoomable, tooltips).
//
// panels: [{title, unit, names, first}], `first` the index of the panel's first column in
// a row [t, col1, col2, ...]; rows: those rows, t ascending.

// the default palette of the ECharts NiceGUI ships (6.x): a series takes the colour of its
// name's place in the legend, as in the after-run ECharts plots, so that a cable has one
// colour in every panel and the same colours before and after the run
const PALETTE = ["#5070dd", "#b6d634", "#505372", "#ff994d", "#0ca8df", "#ffd10a", "#fb628b",
  "#785db0", "#3fbe95"];
// margins (CSS px): the legend's row on top, per panel a title row above and the tick
// labels below the plot area, the time axis' name at the bottom
const LEFT = 60, RIGHT = 14, LEGEND = 22, TITLE = 22, BOTTOM = 20, XNAME = 16;
const FONT = "12px sans-serif";

// a round step of about (hi - lo) / n: 1, 2 or 5 times a power of ten
function step(lo, hi, n) {
  const raw = (hi - lo) / n;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

// the axis range [lo, hi] rounded out to its step, and the step
// (a span below 1e-9 of the values is flat: no steps finer than a float can count)
function axis(lo, hi, n) {
  if (!(hi - lo > 1e-9 * Math.max(Math.abs(lo), Math.abs(hi)))) {
    const d = Math.abs(lo) * 0.1 || 1;
    lo -= d;
    hi += d;
  }
  const s = step(lo, hi, n);
  return [Math.floor(lo / s) * s, Math.ceil(hi / s) * s, s];
}

// the ticks of [lo, hi] at multiples of s
function ticks(lo, hi, s) {
  const out = [];
  if (!(s > 0) || !isFinite(lo) || !isFinite(hi)) return out;
  const k0 = Math.ceil(lo / s - 1e-9);
  for (let k = k0; k * s <= hi + s * 1e-9 && k - k0 < 50; k++) out.push(k * s);
  return out;
}

function label(v, s) {
  const digits = Math.max(0, -Math.floor(Math.log10(s) + 1e-9));
  return (Math.abs(v) < s / 2 ? 0 : v).toFixed(Math.min(digits, 8));
}

export default {
  // contain: a frame repaints the canvas only, never lays out the page around it
  template: `<canvas style="display:block;width:100%;height:100%;contain:strict"></canvas>`,
  mounted() {
    this.ctx = this.$el.getContext("2d", { alpha: false });
    this.drawn = 0; // frames drawn (the browser test counts them)
    this.titleText = ""; // the last panel's title as drawn
    this.args = null;
    this.fit();
    this.observer = new ResizeObserver(() => {
      if (this.fit() && this.args) this.paint(...this.args);
    });
    this.observer.observe(this.$el);
    this.paint([], [], null);
  },
  unmounted() {
    this.observer?.disconnect();
  },
  methods: {
    // the canvas' pixel size follows its CSS size (read only on a resize, never per frame)
    fit() {
      const dpr = window.devicePixelRatio || 1;
      const w = Math.max(1, Math.round(this.$el.clientWidth * dpr));
      const h = Math.max(1, Math.round(this.$el.clientHeight * dpr));
      if (w === this.$el.width && h === this.$el.height) return false;
      this.$el.width = w;
      this.$el.height = h;
      this.dpr = dpr;
      return true;
    },
    // one frame: `rows` then `tip` (the latest row, not kept), the panels' `titles`
    draw(panels, rows, tip, titles) {
      this.args = [panels, tip ? rows.concat([tip]) : rows, titles];
      this.paint(...this.args);
      this.drawn++;
    },
    paint(panels, rows, titles) {
      const c = this.ctx, dpr = this.dpr;
      const W = this.$el.width / dpr, H = this.$el.height / dpr;
      c.setTransform(dpr, 0, 0, dpr, 0, 0);
      c.fillStyle = "#fff";
      c.fillRect(0, 0, W, H);
      if (!panels || !panels.length) return;
      c.font = FONT;
      c.lineJoin = "round";
      const names = [...new Set(panels.flatMap((p) => p.names))];
      const colour = (n) => PALETTE[names.indexOf(n) % PALETTE.length];
      this.legend(c, names, colour, W);
      const n = rows.length;
      // the time axis ends at the data (as the after-run plots' "dataMax")
      const x0 = 0, x1 = n && rows[n - 1][0] > 0 ? rows[n - 1][0] : 1, xs = step(x0, x1, 6);
      const h = (H - LEGEND - XNAME) / panels.length, pw = W - LEFT - RIGHT;
      panels.forEach((p, i) => {
        const y00 = LEGEND + i * h, top = y00 + TITLE, ph = h - TITLE - BOTTOM;
        let lo = Infinity, hi = -Infinity;
        for (let k = 0; k < p.names.length; k++) {
          const j = p.first + k;
          for (let r = 0; r < n; r++) {
            const v = rows[r][j];
            if (v < lo) lo = v;
            if (v > hi) hi = v;
          }
        }
        if (!(lo <= hi)) [lo, hi] = [0, 1];
        const [y0, y1, ys] = axis(lo, hi, 4);
        const X = (t) => LEFT + ((t - x0) / (x1 - x0)) * pw;
        const Y = (v) => top + (1 - (v - y0) / (y1 - y0)) * ph;
        // grid and tick labels
        c.strokeStyle = "#e0e6f1";
        c.lineWidth = 1;
        c.fillStyle = "#6e7079";
        c.beginPath();
        c.textAlign = "right";
        c.textBaseline = "middle";
        for (const v of ticks(y0, y1, ys)) {
          const y = Math.round(Y(v)) + 0.5;
          c.moveTo(LEFT, y);
          c.lineTo(LEFT + pw, y);
          c.fillText(label(v, ys), LEFT - 6, y);
        }
        c.stroke();
        c.textAlign = "center";
        c.textBaseline = "top";
        for (const t of ticks(x0 + xs, x1 - xs / 4, xs)) c.fillText(label(t, xs), X(t), top + ph + 4);
        c.strokeStyle = "#6e7079";
        c.beginPath();
        c.moveTo(LEFT, top + ph + 0.5);
        c.lineTo(LEFT + pw, top + ph + 0.5);
        c.stroke();
        c.textAlign = "right";
        c.textBaseline = "bottom";
        c.fillText(p.unit, LEFT - 6, top - 3);
        if (i === panels.length - 1) {
          c.textAlign = "center";
          c.fillText("t (s)", LEFT + pw / 2, H - 1);
        }
        c.fillStyle = "#464646";
        c.font = "bold 13px sans-serif";
        c.textAlign = "left";
        c.textBaseline = "top";
        const text = (titles && titles[i]) || p.title;
        c.fillText(text, LEFT, y00 + 3);
        c.font = FONT;
        if (i === panels.length - 1) this.titleText = text;
        // the series, clipped to the plot area
        c.save();
        c.beginPath();
        c.rect(LEFT, top, pw, ph);
        c.clip();
        // 1 px: software rasterisation strokes thin lines on a fast path; at 2 px the
        // 10 x 300-point polylines cost several times the whole frame's script
        c.lineWidth = 1;
        for (let k = 0; k < p.names.length; k++) {
          const j = p.first + k;
          c.strokeStyle = colour(p.names[k]);
          c.beginPath();
          for (let r = 0; r < n; r++) {
            const x = X(rows[r][0]), y = Y(rows[r][j]);
            if (r) c.lineTo(x, y);
            else c.moveTo(x, y);
          }
          c.stroke();
        }
        c.restore();
      });
    },
    legend(c, names, colour, W) {
      c.textAlign = "left";
      c.textBaseline = "middle";
      let x = W - RIGHT;
      for (let k = names.length - 1; k >= 0; k--) {
        x -= c.measureText(names[k]).width + 34;
        c.strokeStyle = colour(names[k]);
        c.lineWidth = 2;
        c.beginPath();
        c.moveTo(x, 9);
        c.lineTo(x + 22, 9);
        c.stroke();
        c.fillStyle = "#333";
        c.fillText(names[k], x + 26, 9);
      }
    },
  },
};

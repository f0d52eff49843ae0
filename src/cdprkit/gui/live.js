// One live frame per websocket message (cdprkit.gui.live.LiveFrames): the new plot rows
// (appended to the rows kept here, thinned by half when the server says so; the panels'
// layout with a run's first frame), the robot's state, the 3-D scene calls and the status.
// The rows go to the canvas strip chart (strip.js), the robot state to robot2d.js. Frames are applied in requestAnimationFrame
// (several that arrived in one display frame are applied together) and acknowledged, so the
// server never has more than a couple of frames on their way.
export default {
  // fixed-size status fields (tabular digits): a new text repaints its field and lays out
  // nothing else on the page
  template: `<span class="cdpr-live">
    <span class="cdpr-live-time" style="width:24ch">{{ time }}</span>
    <span class="cdpr-live-rate" style="width:14ch">{{ rate }}</span>
    <span class="cdpr-live-wall" style="width:19ch">{{ wall }}</span>
  </span>`,
  props: { plots: Number, robot: Number, scene: Number },
  data() {
    return { time: "simulated time: 0.000 s", rate: "updates: 0 /s", wall: "" };
  },
  mounted() {
    this.queue = [];
    this.panels = null;
    this.rows = [];
    this.trace = [];
    this.applied = [];
    this.raf = 0;
  },
  methods: {
    frame(msg) {
      this.queue.push(msg);
      if (!this.raf) this.raf = requestAnimationFrame(() => this.apply());
    },
    apply() {
      this.raf = 0;
      const q = this.queue;
      this.queue = [];
      if (!q.length) return;
      for (const m of q) {
        if (m.reset) {
          this.panels = null;
          this.rows = [];
          this.trace = [];
          this.applied = [];
        }
        for (let h = 0; h < (m.thin || 0); h++) {  // the stride doubled: every other row
          this.rows = this.rows.filter((_, i) => i % 2 === 0);
          this.trace = this.trace.filter((_, i) => i % 2 === 0);
        }
        if (m.panels) this.panels = m.panels;
        if (m.rows) for (const r of m.rows) this.rows.push(r);
        if (m.trace) for (const r of m.trace) this.trace.push(r);
      }
      const last = q[q.length - 1];
      const now = performance.now();
      this.applied.push(now);
      while (this.applied.length && now - this.applied[0] > 1000) this.applied.shift();
      const plots = this.plots != null ? getElement(this.plots) : null;
      if (plots && plots.draw) {
        if (this.panels && last.tip) plots.draw(this.panels, this.rows, last.tip, last.titles);
        else if (last.reset) plots.draw(null, [], null, null); // a new run or robot: blank
      }
      const robot = this.robot != null ? getElement(this.robot) : null;
      if (robot && last.robot) {
        robot.draw(last.robot, this.trace, last.trace_tip);
      }
      const scene = this.scene != null ? getElement(this.scene) : null;
      if (scene && last.scene) scene.run_methods(last.scene);
      if (last.time != null) this.time = `simulated time: ${last.time.toFixed(3)} s`;
      this.rate = `updates: ${last.reset ? 0 : this.applied.length} /s`;
      if (last.wall != null) this.wall = `wall time: ${last.wall.toFixed(2)} s`;
      this.$emit("ack", { seq: last.seq });
    },
  },
};

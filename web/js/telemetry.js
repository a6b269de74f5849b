// Telemetry plots (uPlot): fps, latency per pipeline stage, drops, and the live 3D
// error against the synthetic source's truth, from /stats.
import uPlot from 'uplot';

const kWindow = 240;  // samples kept per plot
const kPalette = ['#4ea1ff', '#3ecf8e', '#f5b942', '#ff7ab8', '#c77dff', '#9aa7b6', '#ff5d5d'];
const $ = (id) => document.getElementById(id);

/** A number from a value or a {p50|mean|last} summary. */
function scalar(value) {
  if (typeof value === 'number') return value;
  if (value && typeof value === 'object') return value.p50 ?? value.mean ?? value.last ?? null;
  return null;
}

/** Per-stage latency in ms from {stage_us: µs} or {stage: ms} blocks of /stats. */
function stageLatenciesMs(stats) {
  const out = {};
  const micro = stats.timings_us ?? stats.latency_us ?? stats.timings;
  if (micro && typeof micro === 'object') {
    for (const [key, value] of Object.entries(micro)) {
      const v = scalar(value);
      if (v !== null) out[key.replace(/_us$/, '')] = v / 1000;
    }
  }
  const milli = stats.latency_ms ?? stats.timings_ms;
  if (milli && typeof milli === 'object') {
    for (const [key, value] of Object.entries(milli)) {
      const v = scalar(value);
      if (v !== null) out[key.replace(/_ms$/, '')] = v;
    }
  }
  return out;
}

function networkOf(stats) {
  return stats.network && typeof stats.network === 'object' ? stats.network : stats;
}

function dropsOf(stats) {
  const drops = networkOf(stats).drops ?? stats.drops;
  if (typeof drops === 'number') return drops;
  if (drops && typeof drops.total === 'number') return drops.total;
  return null;
}

function clientsOf(stats) {
  const clients = networkOf(stats).clients ?? stats.clients;
  if (typeof clients === 'number') return clients;
  return Array.isArray(clients) ? clients.length : null;
}

/** Live 3D error against the synthetic truth, mm: {mean, max} or null. */
function errorMmOf(stats) {
  const block = stats.truth_error_mm ?? stats.error_mm ?? stats.truth_error;
  if (typeof block === 'number') return { mean: block, max: null };
  if (block && typeof block === 'object') {
    const mean = block.mean ?? block.mean_mm ?? null;
    const max = block.max ?? block.max_mm ?? null;
    if (mean !== null || max !== null) return { mean, max };
  }
  if (typeof stats.truth_error_m === 'number') return { mean: stats.truth_error_m * 1000, max: null };
  return null;
}

class Plot {
  constructor(container, title, unit, minSpan = 1) {
    this.container = container;
    this.minSpan = minSpan;
    this.title = title;
    this.unit = unit;
    this.names = [];
    this.data = [[]];
    this.plot = null;
  }

  _build() {
    if (this.plot) this.plot.destroy();
    const width = Math.max(120, this.container.clientWidth || 300);
    const series = [{}, ...this.names.map((name, i) => ({
      label: name, stroke: kPalette[i % kPalette.length], width: 1.5, points: { show: false },
      value: (u, v) => (v == null ? '–' : `${v.toFixed(2)}`),
    }))];
    const axis = { stroke: '#8b95a3', grid: { stroke: '#232a33', width: 1 }, ticks: { stroke: '#2a313b' } };
    this.plot = new uPlot({
      title: `${this.title} (${this.unit})`, width, height: 90, series, legend: { live: false },
      scales: { x: { time: true }, y: { range: (u, min, max) => [Math.min(0, min), Math.max((max || 0) * 1.15, this.minSpan)] } },
      axes: [{ ...axis, size: 28 }, { ...axis, size: 44 }],
      cursor: { show: false },
    }, this.data, this.container);
  }

  /** Adds one sample; `values` maps series name -> number|null. */
  push(time, values) {
    const names = Object.keys(values);
    if (names.some((n) => !this.names.includes(n)) || !this.plot) {
      for (const name of names) {
        if (this.names.includes(name)) continue;
        this.names.push(name);
        this.data.push(new Array(this.data[0].length).fill(null));
      }
      this._build();
    }
    this.data[0].push(time);
    this.names.forEach((name, i) => this.data[i + 1].push(values[name] ?? null));
    if (this.data[0].length > kWindow) for (const column of this.data) column.shift();
    this.plot.setData(this.data);
  }

  resize() {
    if (this.plot) this.plot.setSize({ width: Math.max(120, this.container.clientWidth), height: 90 });
  }
}

export class Telemetry {
  constructor(debug) {
    this.debug = debug;
    this.fps = new Plot($('plot-fps'), 'frame rate', 'Hz');
    this.latency = new Plot($('plot-latency'), 'latency per stage', 'ms', 0.05);
    this.drops = new Plot($('plot-drops'), 'dropped messages per second', 'count');
    this.error = new Plot($('plot-error'), '3D error vs truth', 'mm', 0.1);
    this.samples = 0;
    new ResizeObserver(() => [this.fps, this.latency, this.drops, this.error].forEach((p) => p.resize()))
      .observe($('plot-fps'));
  }

  /** Plots one /stats message. */
  setStats(stats) {
    const time = Date.now() / 1000;
    this.samples += 1;
    this.debug.statsSamples = this.samples;
    const fps = scalar(stats.fps ?? stats.pipeline_fps ?? stats.source_fps);
    this.fps.push(time, { pipeline: typeof fps === 'number' ? fps : null, ...(typeof stats.publish_fps === 'number' ? { published: stats.publish_fps } : {}) });
    const stages = stageLatenciesMs(stats);
    if (Object.keys(stages).length) this.latency.push(time, stages);
    const drops = dropsOf(stats);
    // The server counts drops since start; the plot shows the new ones of each second.
    if (drops !== null) {
      const fresh = this.lastDrops == null || drops < this.lastDrops ? 0 : drops - this.lastDrops;
      this.lastDrops = drops;
      this.drops.push(time, { drops: fresh });
    }
    const error = errorMmOf(stats);
    if (error) this.error.push(time, { mean: error.mean, max: error.max });
    const clients = clientsOf(stats);
    const parts = [];
    if (typeof fps === 'number') parts.push(`${fps.toFixed(1)} fps`);
    if (clients !== null) parts.push(`${clients} clients`);
    if (drops !== null) parts.push(`${drops} messages dropped since start (a slow client gets the newest only)`);
    if (error && error.mean != null) parts.push(`error ${error.mean.toFixed(2)} mm`);
    else parts.push('3D error vs truth: none (only a synthetic source with a hand has a truth)');
    $('telemetry-readout').textContent = parts.join(' · ');
  }
}

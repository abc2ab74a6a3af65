// Operator display: listens to the runner's server-sent events (/events) and draws them.
// Read-only by construction: EventSource is the only request the page makes after loading.
'use strict';

const WINDOW_S = 20;          // seconds of history in the charts
const LINK_TIMEOUT_MS = 1000; // no frame for this long: the display itself is flagged stale

const config = { innovation_threshold: 4, joint_limits_deg: [], tracking_stale_ms: 150, tracker_rate_hz: 60 };
// Exposed for the browser test and for anyone debugging the page from the console.
const displayTest = { frames: 0, alarms: [], lastFrameMs: 0, lastFrame: null };
window.displayTest = displayTest;

const $ = (id) => document.getElementById(id);
const fmt = (v, d = 3) => (v === null || v === undefined || !isFinite(v) ? '-' : v.toFixed(d));

// ---- charts ---------------------------------------------------------------------------------
function makeChart(el, series, height = 200, bands = []) {
  const opts = {
    width: Math.max(520, el.parentElement.clientWidth - 12), height,
    scales: { x: { time: false } }, legend: { live: false },
    axes: [{ label: 't [s]' }, {}],
    series: [{ label: 't' }, ...series], bands,
  };
  const data = [[], ...series.map(() => [])];
  return { plot: new uPlot(opts, data, el), data };
}

const charts = {
  errMm: makeChart($('chart-err-mm'), [
    { label: 'vs reference', stroke: '#1565c0', width: 2 },
    { label: 'vs truth', stroke: '#c62828', width: 2 }]),
  errDeg: makeChart($('chart-err-deg'), [
    { label: 'vs reference', stroke: '#1565c0', width: 2 },
    { label: 'vs truth', stroke: '#c62828', width: 2 }]),
  motion: makeChart($('chart-motion'), [
    { label: 'measured', stroke: '#000', width: 1.5 },
    { label: 'GP 150 ms', stroke: '#2e7d32', width: 2 },
    { label: '+2σ', stroke: 'rgba(46,125,50,0.3)' },
    { label: '-2σ', stroke: 'rgba(46,125,50,0.3)' },
    { label: 'truth', stroke: '#9e9e9e', dash: [4, 4] }], 200,
  [{ series: [3, 4], fill: 'rgba(46,125,50,0.15)' }]),
  innov: makeChart($('chart-innov'), [
    { label: '|innovation|', stroke: '#6a1b9a', width: 2 },
    { label: 'threshold', stroke: '#d50000', dash: [6, 4], width: 2 }]),
  depth: makeChart($('chart-depth'), [
    { label: 'tip', stroke: '#1565c0', width: 2 },
    { label: 'plan', stroke: '#000', dash: [5, 5] }]),
};

function push(chart, t, values) {
  const d = chart.data;
  d[0].push(t);
  values.forEach((v, i) => d[i + 1].push(v === undefined ? null : v));
  while (d[0].length && d[0][0] < t - WINDOW_S) d.forEach((s) => s.shift());
}

function clearCharts() {
  Object.values(charts).forEach((c) => c.data.forEach((s) => { s.length = 0; }));
}

// ---- joint margins --------------------------------------------------------------------------
function drawJoints(margins) {
  const rows = margins.map((m, j) => {
    const limit = config.joint_limits_deg[j] || 180;
    const share = Math.max(0, Math.min(1, m / limit));
    return `<span>A${j + 1}</span><div class="bar"><div class="${m < 10 ? 'low' : ''}" style="width:${(share * 100).toFixed(1)}%"></div></div><span>${fmt(m, 1)}°</span>`;
  });
  $('joints').innerHTML = rows.join('');
}

// ---- alarm banner ---------------------------------------------------------------------------
const MODE_CLASS = { startup: 'idle', approach: 'ok', insertion: 'ok', hold: 'hold', retract: 'retract', fault_stop: 'fault' };
let shownTransition = 0;

function clock(ms) { return new Date(ms).toLocaleTimeString([], { hour12: false }) + '.' + String(ms % 1000).padStart(3, '0'); }

function drawBanner(f) {
  const planned = f.reason === 'none' || f.reason === 'ready' || f.reason === 'approach_done' ||
                  f.reason === 'insertion_complete' || f.reason === 'trust_restored' || f.reason === 'retract_done';
  const banner = $('banner');
  banner.className = MODE_CLASS[f.mode] || 'fault';
  $('banner-mode').textContent = f.mode.replace('_', ' ').toUpperCase() + (f.reason !== 'none' ? ` — ${f.reason.replace(/_/g, ' ')}` : '');
  const last = f.transitions[f.transitions.length - 1];
  $('banner-detail').textContent = last
    ? `since t = ${fmt(last.t_s, 2)} s (${clock(last.wall_ms)})${planned ? '' : ' — UNPLANNED'}`
    : '';
  if (last && last.id !== shownTransition) {
    shownTransition = last.id;
    banner.dataset.transition = last.id;
    // Stamp when the browser has painted the new banner (next frame after this update).
    requestAnimationFrame(() => displayTest.alarms.push({
      id: last.id, to: last.to, reason: last.reason, wall_ms: last.wall_ms, shown_ms: Date.now() }));
  }
  $('transitions').textContent = f.transitions.slice().reverse()
    .map((t) => `${clock(t.wall_ms)}  t=${fmt(t.t_s, 3).padStart(8)} s  ` +
      (t.id === 1 || t.from === t.to && t.reason === 'none' ? `run starts in ${t.to}` : `${t.from} -> ${t.to}`) +
      (t.reason !== 'none' ? ` (${t.reason.replace(/_/g, ' ')})` : '')).join('\n');
}

function tile(id, text, bad) {
  const el = $(id);
  el.querySelector('b').textContent = text;
  el.classList.toggle('bad', !!bad);
}

// ---- frames ---------------------------------------------------------------------------------
let lastT = -1, lastRun = -1;

function onFrame(f) {
  displayTest.frames++;
  displayTest.lastFrameMs = Date.now();
  displayTest.lastFrame = f;
  if (f.run !== lastRun || f.t_s < lastT) clearCharts();  // next run of the process
  lastRun = f.run;
  lastT = f.t_s;
  const t = f.t_s;
  const axis = Number($('axis').value);
  push(charts.errMm, t, [f.err_ref_mm, f.err_truth_mm]);
  push(charts.errDeg, t, [f.err_ref_deg, f.err_truth_deg]);
  const p = f.prediction_mm, s = f.prediction_std_mm;
  push(charts.motion, t, [f.gp_ready ? f.measured_mm[axis] : null, p ? p[axis] : null,
    p ? p[axis] + 2 * s[axis] : null, p ? p[axis] - 2 * s[axis] : null, f.truth_motion_mm[axis]]);
  push(charts.innov, t, [f.innovation_peak, config.innovation_threshold]);
  push(charts.depth, t, [f.depth_mm, f.depth_plan_mm]);
  drawBanner(f);
  tile('tile-time', `${fmt(t, 2)} s`);
  tile('tile-depth', `${fmt(f.depth_mm, 1)} / ${fmt(f.depth_plan_mm, 1)} mm`);
  tile('tile-age', `${fmt(f.tracking_age_ms, 0)} ms`, f.tracking_age_ms >= config.tracking_stale_ms);
  tile('tile-dropout', `${fmt(100 * f.dropout_rate, 1)} %`, f.dropout_rate > 0.2);
  tile('tile-bus', f.bus.ok ? `ok, ${f.bus.frames_lost} lost` :
    [f.bus.bus_off && 'BUS OFF', f.bus.heartbeat_lost && 'HEARTBEAT LOST', f.bus.drive_emergency && 'EMCY'].filter(Boolean).join(' '),
  !f.bus.ok || f.bus.frames_lost > 0);
  const minMargin = Math.min(...f.joint_margin_deg);
  tile('tile-margin', `${fmt(minMargin, 1)}° (A${f.joint_margin_deg.indexOf(minMargin) + 1})`, minMargin < 10);
  tile('tile-link', `live, ${f.display_dropped} dropped`);
  drawJoints(f.joint_margin_deg);
}

// Charts are redrawn once per animation frame, however many events arrived.
function redraw() {
  Object.values(charts).forEach((c) => c.plot.setData(c.data));
  if (displayTest.lastFrameMs && Date.now() - displayTest.lastFrameMs > LINK_TIMEOUT_MS) {
    $('banner').className = 'stale';
    $('banner-mode').textContent = 'DISPLAY NOT UPDATING';
    $('banner-detail').textContent = `last data ${clock(displayTest.lastFrameMs)}: the state shown may be out of date`;
    tile('tile-link', 'no data', true);
  }
  requestAnimationFrame(redraw);
}
requestAnimationFrame(redraw);

const events = new EventSource('events');
events.addEventListener('config', (e) => Object.assign(config, JSON.parse(e.data)));
events.onmessage = (e) => onFrame(JSON.parse(e.data));

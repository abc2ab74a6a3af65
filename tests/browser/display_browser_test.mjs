// Browser test of the operator display. Runs the lockstep closed loop twice on the
// occlusion scenario: once plain (the reference), once with --display and, attached to it,
// headless Chromium (the page), a second client, a slow client and a client that hangs up
// mid-stream. Checks that the charts update, that the supervisor's hold shows as an alarm
// within 200 ms of the transition (stamped by the loop when it published the cycle, compared
// with when the page painted it: one wall clock, this machine's), saves a screenshot, and that
// the display run's summary matches the reference (same transitions and final state, no extra
// lost frames). Exit 77 (ctest: skipped) only when Chromium cannot start.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { createRequire } from 'node:module';

const ALARM_LIMIT_MS = 200;
const PACE = 2;  // simulated seconds per wall second while the page watches
const DURATION_S = 24;

function args() {
  const a = {};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['runner', 'node-modules', 'scenario', 'gp-params', 'artifacts'])
    if (!a[k]) throw new Error(`missing --${k}`);
  return a;
}
const opt = args();
fs.mkdirSync(opt.artifacts, { recursive: true });
const require = createRequire(path.join(opt['node-modules'], 'noop.js'));
const { chromium } = require('playwright-core');

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

function runnerArgs(out, extra) {
  return ['--bus', 'inproc', '--lockstep', '--no-baseline', '--no-plots', '--quiet', '--out', out,
    '--gp-params', opt['gp-params'], '--scenario', opt.scenario, '--duration-s', String(DURATION_S), ...extra];
}

function run(out, extra, onStderr) {
  return new Promise((resolve, reject) => {
    const child = spawn(opt.runner, runnerArgs(out, extra), { stdio: ['ignore', 'pipe', 'pipe'] });
    let log = '';
    child.stdout.on('data', (d) => { log += d; });
    child.stderr.on('data', (d) => { log += d; if (onStderr) onStderr(String(d)); });
    child.on('error', reject);
    child.on('exit', (code) => (code === 0 ? resolve(log) : reject(new Error(`runner exit ${code}:\n${log}`))));
  });
}

// An event-stream client: counts frames; `slow` reads one chunk per second; `quitAfter` hangs up.
function sseClient(port, { slow = false, quitAfter = 0 } = {}) {
  const c = { frames: 0, bytes: 0, ended: false, error: null };
  const req = http.get({ host: '127.0.0.1', port, path: '/events' }, (res) => {
    c.status = res.statusCode;
    res.on('data', (d) => {
      c.bytes += d.length;
      c.frames += (String(d).match(/^data: \{/gm) || []).length;
      if (quitAfter && c.frames >= quitAfter) req.destroy();
      if (slow) { res.pause(); setTimeout(() => res.resume(), 1000); }
    });
    res.on('end', () => { c.ended = true; });
  });
  req.on('error', (e) => { c.error = String(e); });
  c.close = () => req.destroy();
  return c;
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function main() {
  let browser;
  try {
    browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true });
  } catch (e) {
    console.log(`SKIP: chromium cannot start here (${String(e).split('\n')[0]})`);
    process.exit(77);
  }

  const refOut = path.join(opt.artifacts, 'reference');
  const dispOut = path.join(opt.artifacts, 'display');
  console.log('reference run (no display) ...');
  await run(refOut, []);

  console.log(`display run (pace ${PACE}) ...`);
  let resolvePort;
  const portKnown = new Promise((r) => { resolvePort = r; });
  const displayRun = run(dispOut, ['--display', '0', '--display-pace', String(PACE)], (text) => {
    const m = text.match(/operator display at http:\/\/127\.0\.0\.1:(\d+)\//);
    if (m) resolvePort(Number(m[1]));
  });
  displayRun.catch(() => {});
  const port = await Promise.race([portKnown, displayRun.then(() => { throw new Error('runner ended before serving'); })]);
  const url = `http://127.0.0.1:${port}/`;

  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const requests = [];
  page.on('request', (r) => requests.push({ method: r.method(), url: r.url() }));
  const consoleErrors = [];
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  const second = sseClient(port);
  const slow = sseClient(port, { slow: true });
  const quitter = sseClient(port, { quitAfter: 5 });

  // Charts update: points and time advance while we watch.
  await page.waitForFunction(() => window.displayTest && window.displayTest.frames > 5, null, { timeout: 60000 });
  const probe = () => page.evaluate(() => ({
    frames: window.displayTest.frames,
    t: window.displayTest.lastFrame.t_s,
    canvases: document.querySelectorAll('canvas').length,
  }));
  const a = await probe();
  await sleep(1000);
  const b = await probe();
  check(b.frames - a.frames >= 15, `page receives frames (${b.frames - a.frames} in 1 s, 20-50 Hz expected)`);
  check(b.t > a.t, `charts advance (t ${a.t.toFixed(2)} -> ${b.t.toFixed(2)} s)`);
  check(a.canvases >= 5, `charts drawn (${a.canvases} canvases)`);

  // The hold alarm.
  await page.waitForFunction(() => window.displayTest.alarms.some((x) => x.to === 'hold' && x.reason === 'tracking_stale'),
    null, { timeout: 90000, polling: 'raf' });
  // Banner read at once, then the screenshot (slow under load): the hold lasts ~1.9 s of wall
  // clock at pace 2 and must not have ended before the banner is checked.
  const alarm = await page.evaluate(() => window.displayTest.alarms.find((x) => x.to === 'hold'));
  const banner = await page.evaluate(() => ({ cls: document.getElementById('banner').className,
    text: document.getElementById('banner').textContent }));
  const screenshot = path.join(opt.artifacts, 'display_hold_alarm.png');
  await page.screenshot({ path: screenshot, fullPage: true });
  const latency = alarm.shown_ms - alarm.wall_ms;
  check(latency >= 0 && latency < ALARM_LIMIT_MS, `hold alarm shown ${latency} ms after the transition (limit ${ALARM_LIMIT_MS} ms)`);
  check(banner.cls === 'hold' && /HOLD/.test(banner.text), `banner: "${banner.text.trim()}" (${banner.cls})`);

  await displayRun;
  await sleep(300);
  second.close();
  slow.close();
  await browser.close();

  const ref = JSON.parse(fs.readFileSync(path.join(refOut, 'summary.json')));
  const disp = JSON.parse(fs.readFileSync(path.join(dispOut, 'summary.json')));
  const tr = (s) => JSON.stringify(s.transitions.map((t) => [t.cycle, t.from, t.to, t.reason]));
  check(tr(ref) === tr(disp), `same transitions with and without the display: ${tr(disp)}`);
  check(ref.supervisor_final_state === disp.supervisor_final_state && ref.supervisor_final_reason === disp.supervisor_final_reason,
    `same final state (${disp.supervisor_final_state}, ${disp.supervisor_final_reason})`);
  check(disp.frames_lost === ref.frames_lost && disp.missing_feedback === ref.missing_feedback,
    `no extra lost frames (${disp.frames_lost} vs ${ref.frames_lost}; missing feedback ${disp.missing_feedback} vs ${ref.missing_feedback})`);
  check(disp.cycles === ref.cycles && disp.deadline_misses === ref.deadline_misses, `same cycles (${disp.cycles}) and deadline misses`);
  const d = disp.display;
  check(d && d.samples_published + d.dropped === disp.cycles, `display counted every cycle (${d.samples_published} published + ${d.dropped} dropped)`);
  check(d.clients_max >= 4, `page + second + slow + quitting client attached at once (clients_max ${d.clients_max})`);
  check(second.frames > 50 && !second.error, `second client received ${second.frames} frames`);
  check(quitter.frames >= 5, `quitting client hung up after ${quitter.frames} frames`);
  check(slow.bytes > 0, `slow client read ${slow.bytes} bytes (it skipped ${d.client_frames_skipped} frames in all)`);
  check(requests.every((r) => r.method === 'GET' && r.url.startsWith(url)),
    `the page made only GET requests to the display (${requests.length}: ${[...new Set(requests.map((r) => new URL(r.url).pathname))].join(' ')})`);
  check(consoleErrors.length === 0, `no page errors ${consoleErrors.join('; ')}`);

  const result = {
    alarm_latency_ms: latency, alarm, screenshot, display: d, pace: PACE,
    tip_error_vs_reference_mm_max: { reference: ref.tip_error_vs_reference_mm.max, display: disp.tip_error_vs_reference_mm.max },
    cycle_compute_us: { reference: ref.cycle_compute_us, display: disp.cycle_compute_us },
    second_client_frames: second.frames, slow_client_bytes: slow.bytes, quitting_client_frames: quitter.frames,
    failures,
  };
  fs.writeFileSync(path.join(opt.artifacts, 'browser_result.json'), JSON.stringify(result, null, 2) + '\n');
  console.log(`screenshot: ${screenshot}\nresult: ${path.join(opt.artifacts, 'browser_result.json')}`);
  if (failures.length) {
    console.log(`${failures.length} check(s) failed`);
    process.exit(1);
  }
  console.log('display browser test passed');
}

main().catch((e) => { console.error(e); process.exit(1); });

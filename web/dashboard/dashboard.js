// The live dashboard of `gearshift serve` (docs/dashboard.md): polls the
// session's state and traces, draws the shift pattern and the traces, and
// sends the operator's commands. Plain JavaScript, no framework, nothing
// loaded from elsewhere.
//
// Units: the API speaks SI (m, N, s, us for tick timing); the page shows
// positions in mm and forces in N, every number with its unit.
'use strict';

(() => {
  // ---------------------------------------------------------------- constants
  // Polling period: requestAnimationFrame runs at the display rate (~60 Hz);
  // polling every 25 ms keeps the page at ~40 Hz without queueing requests.
  const POLL_PERIOD_MS = 25;
  // At most ~30 pointer updates per second while the knob is dragged.
  const POINTER_PERIOD_MS = 33;
  const TRACE_WINDOW_S = 5.0;
  const TRACE_KEEP_S = 6.0;  // a little more than shown, so the left edge is never empty
  const PX_PER_M = 4000;     // pattern drawing scale in SVG user units (4 per mm)
  const LABEL_GAP_M = 0.008; // gear names this far beyond the end stop
  const MARGIN_M = 0.006;
  const SVG_NS = 'http://www.w3.org/2000/svg';

  // What each latched fault means (control/fault.hpp).
  const FAULT_DESCRIPTIONS = {
    none: '',
    non_finite_command: 'NaN or Inf in the command path',
    non_finite_state: 'NaN or Inf in the measured state',
    drive_fault: 'a drive reported a fault',
    device_read_failed: 'reading the device failed',
    device_write_failed: 'the device refused the command',
    stop_requested: 'operator stop requested',
    device_timeout: 'no fresh reading within the communication timeout',
    stale_data: 'sensor data stopped changing',
    overrun_burst: 'too many control cycles in a row missed their deadline',
    velocity_limit: 'knob or joint velocity above the safe maximum',
    torque_limit: 'requested torque far beyond the drives\' limit',
    encoder_spike: 'a joint angle jumped further than the device can move',
    workspace_limit: 'the knob left the configured workspace',
    external_fault: 'tripped from outside the control tick',
    control_stall: 'the control thread stalled: one command was held too long',
  };

  const HTTP_MEANING = {
    400: 'rejected as malformed',
    403: 'refused: missing or wrong token',
    404: 'no such path',
    405: 'wrong method',
    409: 'refused in the current state',
    413: 'body too large',
  };

  // ---------------------------------------------------------------- helpers
  const $ = (id) => document.getElementById(id);
  const token = new URLSearchParams(location.search).get('token') || '';

  function setText(el, text) {
    if (el && el.textContent !== text) el.textContent = text;
  }
  function setAttr(el, name, value) {
    const v = String(value);
    if (el && el.getAttribute(name) !== v) el.setAttribute(name, v);
  }
  const isNum = (x) => typeof x === 'number' && Number.isFinite(x);
  // Fixed-point text without a "-0.0" for values that round to zero.
  const fixed = (x, digits) => x.toFixed(digits).replace(/^-(0\.?0*)$/, '$1');
  const mm = (m, digits = 1) => (isNum(m) ? `${fixed(m * 1000, digits)} mm` : '– mm');
  const newton = (n, digits = 1) => (isNum(n) ? `${fixed(n, digits)} N` : '– N');
  const micros = (us) => (isNum(us) ? `${fixed(us, 1)} µs` : '– µs');
  const count = (n) => (isNum(n) ? String(n) : '–');
  const pair = (v, fmt) => (Array.isArray(v) ? `${fmt(v[0])}  /  ${fmt(v[1])}` : '–');

  function svgEl(name, attrs, parent) {
    const el = document.createElementNS(SVG_NS, name);
    for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, String(v));
    if (parent) parent.appendChild(el);
    return el;
  }

  async function getJSON(path) {
    const res = await fetch(path, { cache: 'no-store' });
    if (!res.ok) throw new Error(`GET ${path}: HTTP ${res.status}`);
    return res.json();
  }

  // ---------------------------------------------------------------- status line
  const statusEl = $('status');
  function setStatus(kind, text, httpStatus) {
    statusEl.dataset.kind = kind;
    if (httpStatus !== undefined) statusEl.dataset.httpStatus = String(httpStatus);
    else delete statusEl.dataset.httpStatus;
    const stamp = new Date().toLocaleTimeString([], { hour12: false });
    setText(statusEl, `${stamp}  ${text}`);
  }

  // POST a command; reports the outcome in the status line. `quiet`: no
  // status line on success (pointer updates at 30 Hz).
  async function post(path, body, label, quiet = false) {
    const headers = { 'Content-Type': 'application/json' };
    if (token) headers['X-Gearshift-Token'] = token;
    let res;
    try {
      res = await fetch(path, { method: 'POST', headers, body: JSON.stringify(body) });
    } catch (err) {
      setStatus('error', `${label}: no answer from the server (${err.message})`);
      return false;
    }
    if (res.ok) {
      if (!quiet) setStatus('ok', `${label}: done`);
      return true;
    }
    let why = '';
    try {
      const doc = await res.json();
      if (doc && typeof doc.error === 'string') why = doc.error;
    } catch (_) {
      // Not JSON: the status code says enough.
    }
    const meaning = HTTP_MEANING[res.status] || 'failed';
    setStatus('error', `${label}: ${meaning} (HTTP ${res.status})${why ? ': ' + why : ''}`, res.status);
    return false;
  }

  // ---------------------------------------------------------------- model
  const model = {
    info: null,
    gearbox: null,         // /api/gearbox document
    generation: null,      // generation of `gearbox`
    gearboxFetching: false,
    state: null,
    trace: [],             // [tick, t, sel, eng, fsel, feng, opsel, openg]
    traceSkipped: 0,       // points the server left out (doc.skipped), in all
    lastTick: 0,
    stabilityInitialised: false,
    gearboxPosting: false,
  };

  // ---------------------------------------------------------------- pattern
  const patternSvg = $('pattern');
  const patternStatic = $('pattern-static');
  const knobMarker = $('knob-marker');
  const targetMarker = $('operator-target');
  const pointerLine = $('pointer-line');
  const geometry = { x0: 0, yTop: 0, width: 400, height: 480 };

  const toSvg = (sel, eng) => [(sel - geometry.x0) * PX_PER_M, (geometry.yTop - eng) * PX_PER_M];
  const fromSvg = (x, y) => [x / PX_PER_M + geometry.x0, geometry.yTop - y / PX_PER_M];

  function drawPattern(box) {
    const grid = box.grid;
    const halfGate = grid.gate_half_width_m;
    const halfLane = grid.neutral_lane_half_width_m;
    let selMin = grid.selection_min_m;
    let selMax = grid.selection_max_m;
    for (const p of box.planes) {
      selMin = Math.min(selMin, p.selection_m - halfGate);
      selMax = Math.max(selMax, p.selection_m + halfGate);
    }
    let reach = halfLane;
    for (const g of box.gears) reach = Math.max(reach, g.end_stop_m, g.engaged_m);
    const axisRoom = 0.010;  // room for the axis labels left and below
    const extent = reach + LABEL_GAP_M + MARGIN_M;
    geometry.x0 = selMin - MARGIN_M - axisRoom;
    geometry.yTop = extent;
    geometry.width = (selMax + MARGIN_M - geometry.x0) * PX_PER_M;
    geometry.height = (2 * extent + axisRoom) * PX_PER_M;
    patternSvg.setAttribute('viewBox', `0 0 ${geometry.width.toFixed(1)} ${geometry.height.toFixed(1)}`);

    patternStatic.replaceChildren();
    const gridLayer = svgEl('g', { class: 'grid' }, patternStatic);
    const wallLayer = svgEl('g', { class: 'walls' }, patternStatic);
    const slotLayer = svgEl('g', { class: 'slots' }, patternStatic);
    const markLayer = svgEl('g', { class: 'marks' }, patternStatic);
    const labelLayer = svgEl('g', { class: 'labels' }, patternStatic);

    // Millimetre grid every 10 mm with labels every 20 mm.
    const [, yBottomAxis] = toSvg(0, -extent);
    const stepM = 0.010;
    for (let s = Math.ceil((selMin - MARGIN_M) / stepM) * stepM; s <= selMax + MARGIN_M + 1e-9; s += stepM) {
      const [x] = toSvg(s, 0);
      svgEl('line', { x1: x, y1: 0, x2: x, y2: yBottomAxis, class: 'grid-line' }, gridLayer);
      const mmValue = Math.round(s * 1000);
      if (mmValue % 20 === 0) {
        const t = svgEl('text', { x, y: yBottomAxis + 14, class: 'axis-tick', 'text-anchor': 'middle' }, gridLayer);
        t.textContent = String(mmValue);
      }
    }
    const [xLeftAxis] = toSvg(selMin - MARGIN_M, 0);
    for (let e = -Math.floor(extent / stepM) * stepM; e <= extent + 1e-9; e += stepM) {
      const [, y] = toSvg(0, e);
      svgEl('line', { x1: xLeftAxis, y1: y, x2: geometry.width, y2: y, class: 'grid-line' }, gridLayer);
      const mmValue = Math.round(e * 1000);
      if (mmValue % 20 === 0) {
        const t = svgEl('text', { x: xLeftAxis - 4, y: y + 4, class: 'axis-tick', 'text-anchor': 'end' }, gridLayer);
        t.textContent = String(mmValue);
      }
    }
    const selLabel = svgEl('text', {
      x: (xLeftAxis + geometry.width) / 2, y: geometry.height - 4, class: 'axis-label', 'text-anchor': 'middle',
    }, gridLayer);
    selLabel.textContent = 'selection [mm]';
    const engLabel = svgEl('text', {
      x: 12, y: geometry.height / 2, class: 'axis-label', 'text-anchor': 'middle',
      transform: `rotate(-90 12 ${geometry.height / 2})`,
    }, gridLayer);
    engLabel.textContent = 'engagement [mm]';

    // Channels: the neutral lane and one gate per gear. Walls are the outline
    // of their union: every channel drawn with a thick stroke first, then all
    // fills on top, so only the outer edges stay visible.
    const channels = [];
    channels.push({ sel0: grid.selection_min_m, sel1: grid.selection_max_m, eng0: -halfLane, eng1: halfLane });
    for (const g of box.gears) {
      const end = g.direction * g.end_stop_m;
      channels.push({
        sel0: g.selection_m - halfGate, sel1: g.selection_m + halfGate,
        eng0: Math.min(0, end), eng1: Math.max(0, end),
      });
    }
    for (const c of channels) {
      const [x0, y0] = toSvg(c.sel0, c.eng1);
      const [x1, y1] = toSvg(c.sel1, c.eng0);
      const attrs = { x: x0, y: y0, width: x1 - x0, height: y1 - y0 };
      svgEl('rect', { ...attrs, class: 'wall' }, wallLayer);
      svgEl('rect', { ...attrs, class: 'slot' }, slotLayer);
    }

    // Per gear: the synchronizer window, the engaged position, and the name.
    for (const g of box.gears) {
      const d = g.direction;
      const [xl, ys0] = toSvg(g.selection_m - halfGate, d * g.sync_start_m);
      const [xr, ys1] = toSvg(g.selection_m + halfGate, d * g.sync_end_m);
      svgEl('rect', {
        x: xl, y: Math.min(ys0, ys1), width: xr - xl, height: Math.max(1.5, Math.abs(ys1 - ys0)),
        class: 'sync-window',
      }, markLayer);
      const [, ye] = toSvg(0, d * g.engaged_m);
      svgEl('line', { x1: xl, y1: ye, x2: xr, y2: ye, class: 'engaged-mark' }, markLayer);
      const [xc, yl] = toSvg(g.selection_m, d * (g.end_stop_m + LABEL_GAP_M));
      const label = svgEl('text', {
        x: xc, y: yl, class: 'gear-label', 'text-anchor': 'middle', 'dominant-baseline': 'central',
        'data-gear': g.name,
      }, labelLayer);
      label.textContent = g.name;
    }
    // Plane names in the lane, small, below the gates' crossing points.
    for (const p of box.planes) {
      const [x] = toSvg(p.selection_m, 0);
      const [, y] = toSvg(0, 0);
      const t = svgEl('text', {
        x, y, class: 'plane-label', 'text-anchor': 'middle', 'dominant-baseline': 'central',
      }, labelLayer);
      t.textContent = p.name;
    }
    // The drawing's scale, for tests and tools that map knob positions to the screen:
    // x = (selection - x0) * k, y = (y_top - engagement) * k in viewBox units.
    setAttr(patternSvg, 'data-x0-m', geometry.x0);
    setAttr(patternSvg, 'data-ytop-m', geometry.yTop);
    setAttr(patternSvg, 'data-px-per-m', PX_PER_M);
    setAttr(patternSvg, 'data-gearbox', box.name);
    setAttr(patternSvg, 'data-generation', box.generation);
  }

  function gearOrder(names) {
    // Forward gears in numeric order, then anything else (R) in profile order.
    const numeric = names.filter((n) => /^\d+$/.test(n)).sort((a, b) => Number(a) - Number(b));
    const other = names.filter((n) => !/^\d+$/.test(n));
    return numeric.concat(other);
  }

  function renderGearList(box) {
    const names = gearOrder(box.gears.map((g) => g.name));
    const list = $('gear-names');
    list.replaceChildren();
    for (const n of names) {
      const li = document.createElement('li');
      li.textContent = n;
      li.dataset.gear = n;
      list.appendChild(li);
    }
    const buttons = $('shift-buttons');
    buttons.replaceChildren();
    for (const n of names.concat(['N'])) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = n;
      b.id = `btn-shift-${n}`;
      b.setAttribute('data-testid', `shift-${n}`);
      b.dataset.gear = n;
      b.title = n === 'N' ? 'shift to neutral' : `shift to ${n}`;
      b.addEventListener('click', () => post('/api/operator', { mode: 'shift', gear: n }, `shift to ${n}`));
      buttons.appendChild(b);
    }
  }

  // `wantedGeneration`: the state's gearbox_generation that asked for it, so
  // a profile whose own generation is numbered differently is fetched once.
  async function refreshGearbox(wantedGeneration) {
    if (model.gearboxFetching) return;
    model.gearboxFetching = true;
    try {
      const box = await getJSON('/api/gearbox');
      model.gearbox = box;
      model.generation = wantedGeneration === undefined ? box.generation : wantedGeneration;
      drawPattern(box);
      renderGearList(box);
      setText($('gearbox-name'), box.name);
      $('gearbox-name').title = box.description || '';
      setText($('gearbox-description'), box.description || '');
      model.dirty = true;
    } catch (err) {
      setStatus('error', `loading the gearbox: ${err.message}`);
    } finally {
      model.gearboxFetching = false;
    }
  }

  // ---------------------------------------------------------------- state view
  function matchOption(select, value) {
    if (typeof value !== 'string') return null;
    for (const o of select.options) {
      if (o.value.toLowerCase() === value.toLowerCase()) return o.value;
    }
    return null;
  }

  // The select shows the gearbox being rendered: a shipped one as itself, a
  // profile from a file (serve --gearbox FILE, a --gearbox-dir file) by its
  // name in a disabled entry of its own, not as whichever shipped name is first.
  function showGearboxChoice(select, value, name) {
    let other = select.querySelector('option[data-other]');
    if (value !== null || typeof name !== 'string') {
      if (other) other.remove();
      if (value !== null && select.value !== value) select.value = value;
      return;
    }
    if (!other) {
      other = document.createElement('option');
      other.dataset.other = 'true';
      other.disabled = true;
      other.value = '';
      select.prepend(other);
    }
    setText(other, `${name} (a file)`);
    if (!other.selected) other.selected = true;
  }

  function renderState(s) {
    const engaged = s.gear === null || s.gear === undefined ? 'N' : String(s.gear);
    setText($('engaged-gear'), engaged);
    setAttr($('engaged-gear'), 'data-gear', engaged);
    setText($('lifecycle'), s.lifecycle);
    setAttr($('lifecycle'), 'data-lifecycle', s.lifecycle);
    setText($('selection-state'), s.selection_state);
    setText($('engagement-state'), s.engagement_state);

    const fault = s.fault || 'none';
    setText($('fault-cause'), fault);
    setText($('fault-description'), fault === 'none' ? 'no fault latched' : (FAULT_DESCRIPTIONS[fault] || 'latched'));
    setAttr($('fault-box'), 'data-fault', fault);
    document.body.classList.toggle('faulted', fault !== 'none');

    const ramp = isNum(s.ramp) ? Math.max(0, Math.min(1, s.ramp)) : 0;
    setText($('ramp'), isNum(s.ramp) ? `${(s.ramp * 100).toFixed(0)} %` : '– %');
    $('ramp-fill').style.width = `${(ramp * 100).toFixed(1)}%`;
    setText($('stability-current'), s.stability || '–');

    setText($('session-time'), isNum(s.time_s) ? `${s.time_s.toFixed(1)} s` : '– s');
    setText($('force-rendered'), pair(s.rendered_force_n, newton));
    setText($('force-commanded'), pair(s.commanded_force_n, newton));
    setText($('force-operator'), pair(s.operator_force_n, newton));

    const t = s.timing || {};
    setText($('timing-last-tick'), micros(t.last_tick_us));
    setText($('timing-max-tick'), micros(t.max_tick_us));
    setText($('timing-last-wakeup'), micros(t.last_wakeup_us));
    setText($('timing-max-wakeup'), micros(t.max_wakeup_us));
    setText($('timing-overruns'), count(t.overruns));
    setText($('timing-missed'), count(t.missed_deadlines));
    setText($('timing-dropped'), count(t.telemetry_dropped));
    $('timing-overruns').classList.toggle('warn', t.overruns > 0);
    $('timing-missed').classList.toggle('warn', t.missed_deadlines > 0);
    $('timing-dropped').classList.toggle('warn', t.telemetry_dropped > 0);

    // Knob and hand on the pattern.
    const knob = Array.isArray(s.knob_m) ? s.knob_m : [0, 0];
    setText($('knob-sel'), mm(knob[0]));
    setText($('knob-eng'), mm(knob[1]));
    const [kx, ky] = toSvg(knob[0], knob[1]);
    setAttr(knobMarker, 'cx', kx.toFixed(2));
    setAttr(knobMarker, 'cy', ky.toFixed(2));
    setAttr(knobMarker, 'data-knob-x', kx.toFixed(2));
    setAttr(knobMarker, 'data-knob-y', ky.toFixed(2));
    setAttr(knobMarker, 'data-knob-sel-m', knob[0]);
    setAttr(knobMarker, 'data-knob-eng-m', knob[1]);
    knobMarker.classList.toggle('engaged', engaged !== 'N');

    const op = s.operator || {};
    const mode = op.mode || 'idle';
    setText($('operator-mode'), mode);
    const showTarget = mode !== 'idle' && Array.isArray(op.target_m);
    if (showTarget) {
      const [tx, ty] = toSvg(op.target_m[0], op.target_m[1]);
      setAttr(targetMarker, 'transform', `translate(${tx.toFixed(2)} ${ty.toFixed(2)})`);
      setAttr(pointerLine, 'x1', tx.toFixed(2));
      setAttr(pointerLine, 'y1', ty.toFixed(2));
      setAttr(pointerLine, 'x2', kx.toFixed(2));
      setAttr(pointerLine, 'y2', ky.toFixed(2));
    }
    setAttr(targetMarker, 'visibility', showTarget ? 'visible' : 'hidden');
    setAttr(pointerLine, 'visibility', showTarget && mode === 'pointer' ? 'visible' : 'hidden');

    for (const li of $('gear-names').children) li.classList.toggle('engaged', li.dataset.gear === engaged);
    for (const b of $('shift-buttons').children) b.classList.toggle('engaged', b.dataset.gear === engaged);
    for (const t2 of patternStatic.querySelectorAll('.gear-label')) {
      t2.classList.toggle('engaged', t2.dataset.gear === engaged);
    }

    renderRecording(s.recording);

    // Follow the session's gearbox in the select unless the user is choosing.
    const gbSelect = $('gearbox-select');
    if (!model.gearboxPosting && document.activeElement !== gbSelect) {
      showGearboxChoice(gbSelect, matchOption(gbSelect, s.gearbox), s.gearbox);
    }
    if (!model.stabilityInitialised && typeof s.stability === 'string') {
      applySpecToControls(s.stability);
      model.stabilityInitialised = true;
    }
  }

  // The Record button and what the recording has written (state.recording).
  function renderRecording(r) {
    if (!r) return;
    const button = $('btn-record');
    const line = $('recording');
    setText(button, r.active ? 'Stop recording' : 'Record');
    setAttr(button, 'aria-pressed', r.active ? 'true' : 'false');
    button.classList.toggle('recording', r.active);
    setAttr(line, 'data-active', r.active ? 'true' : 'false');
    setAttr(line, 'data-rows', r.rows);
    let text = 'every control cycle to a CSV log (serve --record-dir)';
    if (r.active) {
      text = `recording ${r.file}: ${count(r.rows)} cycles`;
    } else if (r.error) {
      text = `not saved: ${r.error}`;
    } else if (r.file) {
      text = `saved ${r.file}: ${count(r.rows)} cycles`;
    }
    if (r.dropped > 0) text += `, ${count(r.dropped)} lost`;
    setText(line, text);
    line.classList.toggle('warn', Boolean(r.error) || r.dropped > 0);
  }

  function applySpecToControls(spec) {
    const colon = spec.indexOf(':');
    const name = colon < 0 ? spec : spec.slice(0, colon);
    const params = colon < 0 ? '' : spec.slice(colon + 1);
    const v = matchOption($('stability-select'), name);
    if (v !== null) $('stability-select').value = v;
    $('stability-params').value = params;
  }

  // ---------------------------------------------------------------- traces
  const COLORS = {
    sel: '#f0a040',
    eng: '#4aa8ff',
    axis: '#8a96a8',
    grid: 'rgba(138,150,168,0.18)',
    text: '#c9d3e0',
  };

  function niceCeil(x) {
    const steps = [1, 2, 2.5, 5, 10];
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    for (const s of steps) if (s * p >= x) return s * p;
    return 10 * p;
  }

  function prepareCanvas(canvas) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(100, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(60, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return { ctx, w: w / dpr, h: h / dpr };
  }

  // One strip chart: series = [{column, scale, color, dash, label}], y range
  // in display units, time axis the last TRACE_WINDOW_S seconds.
  function drawChart(canvas, title, unit, yMin, yMax, series) {
    const { ctx, w, h } = prepareCanvas(canvas);
    setAttr(canvas, 'data-points', model.trace.length);
    ctx.clearRect(0, 0, w, h);
    const left = 58, right = 12, top = 24, bottom = 34;
    const pw = w - left - right, ph = h - top - bottom;
    const pts = model.trace;
    const tEnd = pts.length ? pts[pts.length - 1][1] : 0;
    const tStart = tEnd - TRACE_WINDOW_S;
    const xOf = (t) => left + ((t - tStart) / TRACE_WINDOW_S) * pw;
    const yOf = (v) => top + (1 - (v - yMin) / (yMax - yMin)) * ph;

    ctx.font = '11px ui-monospace, "DejaVu Sans Mono", monospace';
    ctx.lineWidth = 1;
    // Grid and y ticks.
    const yStep = niceCeil((yMax - yMin) / 6);
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (let v = Math.ceil(yMin / yStep) * yStep; v <= yMax + 1e-9; v += yStep) {
      const y = yOf(v);
      ctx.strokeStyle = Math.abs(v) < 1e-9 ? 'rgba(138,150,168,0.45)' : COLORS.grid;
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + pw, y);
      ctx.stroke();
      ctx.fillStyle = COLORS.axis;
      ctx.fillText(String(Math.round(v * 100) / 100), left - 6, y);
    }
    // Time ticks: seconds before now.
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (let k = 0; k <= TRACE_WINDOW_S; ++k) {
      const x = left + (1 - k / TRACE_WINDOW_S) * pw;
      ctx.strokeStyle = COLORS.grid;
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + ph);
      ctx.stroke();
      ctx.fillStyle = COLORS.axis;
      ctx.fillText(k === 0 ? '0' : `−${k}`, x, top + ph + 5);
    }
    ctx.strokeStyle = COLORS.axis;
    ctx.strokeRect(left + 0.5, top + 0.5, pw, ph);
    ctx.fillStyle = COLORS.axis;
    ctx.fillText('time [s]', left + pw / 2, top + ph + 19);
    ctx.save();
    ctx.translate(13, top + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(`${title} [${unit}]`, 0, 0);
    ctx.restore();

    // Legend.
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    let lx = left;
    for (const s of series) {
      ctx.strokeStyle = s.color;
      ctx.lineWidth = 2;
      ctx.setLineDash(s.dash || []);
      ctx.beginPath();
      ctx.moveTo(lx, 11);
      ctx.lineTo(lx + 20, 11);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = COLORS.text;
      ctx.fillText(s.label, lx + 25, 11);
      lx += 25 + ctx.measureText(s.label).width + 18;
    }

    // Series, clipped to the plot.
    ctx.save();
    ctx.beginPath();
    ctx.rect(left, top, pw, ph);
    ctx.clip();
    for (const s of series) {
      ctx.strokeStyle = s.color;
      ctx.lineWidth = 1.6;
      ctx.setLineDash(s.dash || []);
      ctx.beginPath();
      let started = false;
      for (const p of pts) {
        if (p[1] < tStart) continue;
        const x = xOf(p[1]);
        const y = yOf(p[s.column] * s.scale);
        if (!started) {
          ctx.moveTo(x, y);
          started = true;
        } else {
          ctx.lineTo(x, y);
        }
      }
      ctx.stroke();
    }
    ctx.setLineDash([]);
    ctx.restore();
  }

  let forceRange = 20;
  function drawTraces() {
    let posRange = 60;
    if (model.gearbox) {
      let reach = 0;
      for (const g of model.gearbox.gears) reach = Math.max(reach, g.end_stop_m, Math.abs(g.selection_m));
      posRange = Math.max(10, Math.ceil((reach * 1000 + 4) / 10) * 10);
    }
    drawChart($('trace-position'), 'position', 'mm', -posRange, posRange, [
      { column: 2, scale: 1000, color: COLORS.sel, label: 'selection' },
      { column: 3, scale: 1000, color: COLORS.eng, label: 'engagement' },
    ]);
    // Force range: grows at once with the data, shrinks slowly (no jitter).
    let peak = 0;
    const tEnd = model.trace.length ? model.trace[model.trace.length - 1][1] : 0;
    for (const p of model.trace) {
      if (p[1] < tEnd - TRACE_WINDOW_S) continue;
      for (let c = 4; c < 8; ++c) if (isNum(p[c])) peak = Math.max(peak, Math.abs(p[c]));
    }
    const wanted = Math.max(20, niceCeil(peak * 1.1));
    if (wanted > forceRange || wanted < forceRange / 2.5) forceRange = wanted;
    drawChart($('trace-force'), 'force', 'N', -forceRange, forceRange, [
      { column: 4, scale: 1, color: COLORS.sel, label: 'commanded sel' },
      { column: 5, scale: 1, color: COLORS.eng, label: 'commanded eng' },
      { column: 6, scale: 1, color: COLORS.sel, dash: [5, 4], label: 'operator sel' },
      { column: 7, scale: 1, color: COLORS.eng, dash: [5, 4], label: 'operator eng' },
    ]);
  }

  function appendTrace(doc) {
    const points = Array.isArray(doc.points) ? doc.points : [];
    if (isNum(doc.last_tick) && doc.last_tick < model.lastTick) {
      // The session restarted: start over.
      model.trace = [];
      model.lastTick = 0;
    }
    if (isNum(doc.skipped) && doc.skipped > 0) {
      // The page fell behind (a hidden tab): the server sent the newest
      // points and left out the ones between. Start over from them rather
      // than draw a line across the gap.
      model.trace = [];
      model.traceSkipped += doc.skipped;
      setAttr($('trace-position'), 'data-skipped', model.traceSkipped);
      setStatus('warn', `trace: ${doc.skipped} points left out (the page fell behind)`);
    }
    for (const p of points) {
      if (Array.isArray(p) && p.length >= 8 && p[0] > model.lastTick) {
        model.trace.push(p);
        model.lastTick = p[0];
      }
    }
    if (model.trace.length) {
      const tMin = model.trace[model.trace.length - 1][1] - TRACE_KEEP_S;
      let drop = 0;
      while (drop < model.trace.length && model.trace[drop][1] < tMin) ++drop;
      if (drop) model.trace.splice(0, drop);
    }
    return points.length > 0;
  }

  // ---------------------------------------------------------------- polling
  const connectionEl = $('connection');
  let pollInFlight = false;
  let nextPollAt = 0;
  let pollsThisSecond = 0;
  let pollWindowStart = performance.now();

  function setConnection(state, text) {
    setAttr(connectionEl, 'data-state', state);
    setText(connectionEl, text);
  }

  async function poll() {
    pollInFlight = true;
    try {
      const [state, trace] = await Promise.all([
        getJSON('/api/state'),
        getJSON(`/api/trace?since=${model.lastTick}`),
      ]);
      model.state = state;
      if (appendTrace(trace)) model.tracesDirty = true;
      model.dirty = true;
      setConnection('live', 'live');
      if (state.gearbox_generation !== model.generation) refreshGearbox(state.gearbox_generation);
      ++pollsThisSecond;
    } catch (err) {
      setConnection('lost', 'no connection');
    } finally {
      pollInFlight = false;
    }
  }

  function frame(now) {
    requestAnimationFrame(frame);
    // The schedule advances by the period, not from the frame that polled, so
    // the mean rate is 1/POLL_PERIOD_MS even though frames come every 16.7 ms.
    if (!pollInFlight && now >= nextPollAt) {
      nextPollAt = Math.max(nextPollAt + POLL_PERIOD_MS, now - POLL_PERIOD_MS);
      poll();
    }
    if (now - pollWindowStart >= 1000) {
      setText($('poll-rate'), `${Math.round((pollsThisSecond * 1000) / (now - pollWindowStart))} Hz`);
      pollsThisSecond = 0;
      pollWindowStart = now;
    }
    if (model.dirty && model.state && model.gearbox) {
      model.dirty = false;
      renderState(model.state);
    }
    if (model.tracesDirty) {
      model.tracesDirty = false;
      drawTraces();
    }
  }

  // ---------------------------------------------------------------- pointer drag
  const drag = { active: false, pointerId: null, pending: null, lastSent: -Infinity, timer: 0, inFlight: false };
  let commandChain = Promise.resolve();  // keeps pointer updates and the release in order

  function eventToKnob(ev) {
    const ctm = patternSvg.getScreenCTM();
    if (!ctm) return null;
    const pt = new DOMPoint(ev.clientX, ev.clientY).matrixTransform(ctm.inverse());
    return fromSvg(pt.x, pt.y);
  }

  function flushPointer() {
    drag.timer = 0;
    if (!drag.active || !drag.pending || drag.inFlight) return;
    const target = drag.pending;
    drag.pending = null;
    drag.lastSent = performance.now();
    drag.inFlight = true;
    commandChain = commandChain
      .then(() => post('/api/operator', { mode: 'pointer', target_m: target }, 'pointer', true))
      .finally(() => {
        drag.inFlight = false;
        if (drag.pending) schedulePointer();
      });
  }

  function schedulePointer() {
    if (drag.timer || drag.inFlight) return;
    const wait = POINTER_PERIOD_MS - (performance.now() - drag.lastSent);
    if (wait <= 0) flushPointer();
    else drag.timer = setTimeout(flushPointer, wait);
  }

  function endDrag() {
    if (!drag.active) return;
    drag.active = false;
    drag.pending = null;
    if (drag.timer) clearTimeout(drag.timer);
    drag.timer = 0;
    patternSvg.classList.remove('dragging');
    commandChain = commandChain.then(() => post('/api/operator', { mode: 'release' }, 'release'));
  }

  // The built-in simulated lever has a simulated hand to move; a device on a
  // bus (info.simulated false) has a person's, and refuses the pointer (409).
  function hasSimulatedHand() {
    return !model.info || model.info.simulated !== false;
  }

  patternSvg.addEventListener('pointerdown', (ev) => {
    if (ev.button !== 0 || !hasSimulatedHand()) return;
    const target = eventToKnob(ev);
    if (!target) return;
    ev.preventDefault();
    drag.active = true;
    drag.pointerId = ev.pointerId;
    patternSvg.setPointerCapture(ev.pointerId);
    patternSvg.classList.add('dragging');
    drag.pending = target;
    schedulePointer();
  });
  patternSvg.addEventListener('pointermove', (ev) => {
    if (!drag.active || ev.pointerId !== drag.pointerId) return;
    const target = eventToKnob(ev);
    if (!target) return;
    drag.pending = target;
    schedulePointer();
  });
  patternSvg.addEventListener('pointerup', endDrag);
  patternSvg.addEventListener('pointercancel', endDrag);
  patternSvg.addEventListener('lostpointercapture', endDrag);

  // ---------------------------------------------------------------- controls
  $('btn-enable').addEventListener('click', () => post('/api/enable', {}, 'enable'));
  $('btn-disable').addEventListener('click', () => post('/api/disable', {}, 'disable'));
  $('btn-reset').addEventListener('click', () => post('/api/reset', {}, 'reset'));
  $('btn-release').addEventListener('click', () => post('/api/operator', { mode: 'release' }, 'hands off'));
  $('btn-record').addEventListener('click', () => {
    const on = !(model.state && model.state.recording && model.state.recording.active);
    post('/api/record', { on }, on ? 'record' : 'stop recording');
  });

  $('gearbox-select').addEventListener('change', async (ev) => {
    const name = ev.target.value;
    model.gearboxPosting = true;
    try {
      await post('/api/gearbox', { gearbox: name }, `gearbox ${name}`);
    } finally {
      model.gearboxPosting = false;
      model.dirty = true;  // the next state puts the select back if refused
      ev.target.blur();
    }
  });

  function applyStability() {
    const method = $('stability-select').value;
    const params = $('stability-params').value.trim();
    const spec = params ? `${method}:${params}` : method;
    post('/api/params', { stability: spec }, `stability ${spec}`);
  }
  $('btn-apply-stability').addEventListener('click', applyStability);
  $('stability-params').addEventListener('keydown', (ev) => {
    if (ev.key === 'Enter') applyStability();
  });

  // ---------------------------------------------------------------- start-up
  function fillSelect(select, names) {
    select.replaceChildren();
    for (const n of names) {
      const o = document.createElement('option');
      o.value = n;
      o.textContent = n;
      select.appendChild(o);
    }
  }

  async function loadInfo() {
    try {
      const info = await getJSON('/api/info');
      model.info = info;
      setText($('device-name'), `${info.device}${info.simulated ? ' (simulated)' : ''}`);
      $('device-name').title = info.device_description || '';
      setText($('device-description'), info.device_description || '');
      setText($('control-rate'), isNum(info.control_rate_hz) ? `${info.control_rate_hz.toFixed(0)} Hz` : '– Hz');
      fillSelect($('gearbox-select'), info.gearboxes || []);
      fillSelect($('stability-select'), info.stability_methods || []);
      const hand = hasSimulatedHand();
      $('hand-controls').hidden = !hand;
      $('hand-note').hidden = hand;
      $('pattern-hint').hidden = !hand;
      model.dirty = true;
    } catch (err) {
      setStatus('error', `loading /api/info: ${err.message}; retrying`);
      setTimeout(loadInfo, 1000);
    }
  }

  if (!token) {
    $('token-warning').hidden = false;
    setStatus('warn', 'no token in the address: commands will be refused');
  }
  loadInfo();
  refreshGearbox();
  window.addEventListener('resize', () => { model.tracesDirty = true; });
  requestAnimationFrame(frame);
})();

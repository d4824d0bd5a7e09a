// grasp viewer: one condition of the tripod grasp in 3-D, predicted by grasp-server's HTTP/JSON API.
// Plain script (no build step, no modules): three.js r111 from Debian's libjs-three as the global THREE.
//
// The condition shown is held in proto3 JSON (the API's own field names, SI units); each control
// writes only its own field into it, so a condition loaded from a batch is sent exactly as the file
// gives it until a control changes. Every number shown from an answer carries data-field (its path
// in the answer) and data-value (the double as received, in the wire's SI unit).
'use strict';

(function () {
  const FINGERS = ['thumb', 'index', 'middle'];
  const COLOR = { thumb: 0xd62728, index: 0x1f62c4, middle: 0x2a9d3a };
  const LIGHT = { thumb: 0xf4a3a4, index: 0x9dbcf0, middle: 0x9fdca8 };
  const DARK = { thumb: 0x6e1010, index: 0x0c2c5e, middle: 0x0f4d18 };
  const ERROR_FIELD = ['thumbRad', 'indexRad', 'middleRad'];
  const DEG = Math.PI / 180;
  const DEBOUNCE_MS = 150;
  const MODELS = ['MODEL_UNSPECIFIED', 'MODEL_MIN_TORQUE', 'MODEL_VIRTUAL_FINGER',
    'MODEL_STABLE_MIN_TORQUE', 'MODEL_TORQUE_STABILITY_TRADEOFF'];
  const PRESETS = ['WEIGHT_PRESET_UNSPECIFIED', 'WEIGHT_PRESET_KB', 'WEIGHT_PRESET_KH'];

  const $ = (id) => document.getElementById(id);

  // ---------------------------------------------------------------------------------------------
  // State

  function contactAt(xM, yM, zM, angleDeg) {
    const a = angleDeg * DEG;
    return { positionM: { x: xM, y: yM, z: zM }, normal: { x: Math.cos(a), y: Math.sin(a), z: 0 },
      frictionCoefficient: 1 };
  }

  // The paper's layout (the first condition of data/example-batch.json): the thumb facing the
  // index and middle fingers 55 mm away, Kh, a 5 N grip force, a 2 N object.
  function defaultCondition() {
    return {
      contacts: [contactAt(0, -0.035, 0, 90), contactAt(-0.021, 0.02, 0, -90), contactAt(0.021, 0.02, 0, -90)],
      weights: { preset: 'WEIGHT_PRESET_KH' },
      objectWeight: { weightN: 2 },
      gripForceN: 5,
      model: 'MODEL_MIN_TORQUE',
    };
  }

  const state = {
    condition: defaultCondition(),
    observed: null,        // the batch condition's observed forces ({forcesN: [...]}) or null
    batch: null,           // {request, index}: a loaded batch (proto3 JSON, lowerCamelCase keys)
    seq: 0,                // the latest request's number
    timer: null,
    answer: null,          // {prediction, angularErrors}: the answer shown
  };

  // ---------------------------------------------------------------------------------------------
  // proto3 JSON helpers: a batch file may spell fields in snake_case and enums by number

  function camel(key) { return key.replace(/_([a-z0-9])/g, (m, c) => c.toUpperCase()); }

  function camelKeys(value) {
    if (Array.isArray(value)) return value.map(camelKeys);
    if (value && typeof value === 'object') {
      const out = {};
      for (const [k, v] of Object.entries(value)) out[camel(k)] = camelKeys(v);
      return out;
    }
    return value;
  }

  function enumName(value, names) { return typeof value === 'number' ? (names[value] || String(value)) : value; }

  function copy(x) { return x === undefined ? undefined : JSON.parse(JSON.stringify(x)); }

  // A batch condition as it stands alone: the batch options it relies on written into it, as
  // EvaluateConditions applies them (weights, gravity's object weight, grip force, model, stability).
  function effectiveCondition(batchCondition, options) {
    const c = copy(batchCondition.condition || {});
    const o = options || {};
    if (c.model !== undefined) c.model = enumName(c.model, MODELS);
    if (c.weights && c.weights.preset !== undefined) c.weights.preset = enumName(c.weights.preset, PRESETS);
    if (!c.weights) c.weights = o.weights ? copy(o.weights) : { preset: 'WEIGHT_PRESET_KB' };
    if (c.weights.preset !== undefined) c.weights.preset = enumName(c.weights.preset, PRESETS);
    if (!c.externalWrench && !c.objectWeight && o.gravity) c.objectWeight = { weightN: o.objectWeightN || 2 };
    if (c.gripForceN === undefined && o.gripForceN !== undefined) c.gripForceN = o.gripForceN;
    if (!c.model || c.model === 'MODEL_UNSPECIFIED') c.model = o.model ? enumName(o.model, MODELS) : 'MODEL_MIN_TORQUE';
    if (c.model === 'MODEL_UNSPECIFIED') c.model = 'MODEL_MIN_TORQUE';
    if (!c.stability && o.stability) c.stability = copy(o.stability);
    return c;
  }

  // ---------------------------------------------------------------------------------------------
  // Controls

  function numberInput(id, title) {
    const input = document.createElement('input');
    input.type = 'number';
    input.id = id;
    input.step = 'any';
    if (title) input.title = title;
    return input;
  }

  function buildControls() {
    const rows = $('contact-rows');
    for (const f of FINGERS) {
      const tr = document.createElement('tr');
      tr.className = f;
      const name = document.createElement('th');
      name.textContent = f;
      name.style.color = '#' + COLOR[f].toString(16).padStart(6, '0');
      tr.appendChild(name);
      for (const [suffix, title] of [['x', 'x, mm'], ['y', 'y, mm'], ['z', 'z, mm'],
        ['angle', 'normal direction in the x-y plane, deg from +x'], ['mu', 'friction coefficient']]) {
        const td = document.createElement('td');
        const input = numberInput(`${f}-${suffix}`, `${f}: ${title}`);
        if (suffix === 'mu') input.min = '0';
        td.appendChild(input);
        tr.appendChild(td);
      }
      rows.appendChild(tr);
    }
    const grid = $('custom-grid');
    FINGERS.forEach((f, i) => {
      const label = document.createElement('span');
      label.textContent = f;
      grid.appendChild(label);
      for (let j = 0; j < 4; j++) {
        const input = numberInput(`w-${4 * i + j}`, `${f} joint ${j + 1} weight (dimensionless)`);
        input.value = '1';
        input.min = '0';
        grid.appendChild(input);
      }
    });
  }

  function shortNumber(x) { return String(Number(x.toFixed(6))); }

  // The controls from state.condition.
  function fillControls() {
    const c = state.condition;
    FINGERS.forEach((f, i) => {
      const k = (c.contacts || [])[i] || {};
      const p = k.positionM || {};
      const n = k.normal || {};
      $(`${f}-x`).value = shortNumber(1000 * (p.x || 0));
      $(`${f}-y`).value = shortNumber(1000 * (p.y || 0));
      $(`${f}-z`).value = shortNumber(1000 * (p.z || 0));
      $(`${f}-angle`).value = shortNumber(Math.atan2(n.y || 0, n.x || 0) / DEG);
      $(`${f}-mu`).value = shortNumber(k.frictionCoefficient || 0);
    });
    const tilted = (c.contacts || []).some((k) => k.normal && Math.abs(k.normal.z || 0) > 1e-12);
    $('tilt-note').hidden = !tilted;

    const w = c.weights || { preset: 'WEIGHT_PRESET_KB' };
    const preset = enumName(w.preset, PRESETS);
    $('weights-kb').checked = !w.custom && !w.signDependent && preset !== 'WEIGHT_PRESET_KH';
    $('weights-kh').checked = preset === 'WEIGHT_PRESET_KH';
    $('weights-custom').checked = !!w.custom;
    if (w.custom) (w.custom.values || []).forEach((v, j) => { if (j < 12) $(`w-${j}`).value = String(v); });
    $('custom-weights').hidden = !w.custom;
    $('weights-other').hidden = !w.signDependent;

    $('grip-hold').checked = c.gripForceN !== undefined;
    if (c.gripForceN !== undefined) $('grip-force').value = String(c.gripForceN);
    $('gravity').checked = !!c.objectWeight;
    if (c.objectWeight) $('object-weight').value = String(c.objectWeight.weightN || 0);
    $('wrench-note').hidden = !c.externalWrench;

    $('model').value = enumName(c.model, MODELS) || 'MODEL_MIN_TORQUE';
    const s = c.stability || {};
    $('stability-margin').value = shortNumber((s.marginRad || 0) / DEG);
    $('stability-weight').value = String(s.weightNmPerRad || 0);
  }

  // The number in an input, or NaN (marked invalid) when it is empty or not a finite number.
  function readNumber(input) {
    const text = input.value.trim();
    const x = text === '' ? NaN : Number(text);
    input.classList.toggle('invalid', !Number.isFinite(x));
    return x;
  }

  // Each control writes its own field of state.condition; returns false when its input is not a number.
  function applyControl(id) {
    const c = state.condition;
    const m = /^(thumb|index|middle)-(x|y|z|angle|mu)$/.exec(id);
    if (m) {
      const k = c.contacts[FINGERS.indexOf(m[1])];
      const x = readNumber($(id));
      if (!Number.isFinite(x)) return false;
      if (m[2] === 'angle') {
        const nz = (k.normal && k.normal.z) || 0;
        const r = Math.sqrt(Math.max(0, 1 - nz * nz));
        k.normal = { x: r * Math.cos(x * DEG), y: r * Math.sin(x * DEG), z: nz };
      } else if (m[2] === 'mu') {
        k.frictionCoefficient = x;
      } else {
        k.positionM = Object.assign({ x: 0, y: 0, z: 0 }, k.positionM);
        k.positionM[m[2]] = x / 1000;
      }
      return true;
    }
    if (id.startsWith('weights-') || /^w-\d+$/.test(id)) {
      const choice = $('weights-custom').checked ? 'custom' : $('weights-kh').checked ? 'kh' : 'kb';
      $('custom-weights').hidden = choice !== 'custom';
      $('weights-other').hidden = true;
      if (choice === 'custom') {
        const values = [];
        let ok = true;
        for (let j = 0; j < 12; j++) {
          const v = readNumber($(`w-${j}`));
          ok = ok && Number.isFinite(v);
          values.push(v);
        }
        if (!ok) return false;
        c.weights = { custom: { values } };
      } else {
        c.weights = { preset: choice === 'kh' ? 'WEIGHT_PRESET_KH' : 'WEIGHT_PRESET_KB' };
      }
      return true;
    }
    if (id === 'grip-hold' || id === 'grip-force') {
      if (!$('grip-hold').checked) { delete c.gripForceN; $('grip-force').classList.remove('invalid'); return true; }
      const g = readNumber($('grip-force'));
      if (!Number.isFinite(g)) return false;
      c.gripForceN = g;
      return true;
    }
    if (id === 'gravity' || id === 'object-weight') {
      if (!$('gravity').checked) {
        delete c.objectWeight;
        $('object-weight').classList.remove('invalid');
        return true;
      }
      const w = readNumber($('object-weight'));
      if (!Number.isFinite(w)) return false;
      delete c.externalWrench;
      $('wrench-note').hidden = true;
      c.objectWeight = Object.assign({}, c.objectWeight, { weightN: w });
      return true;
    }
    if (id === 'model') { c.model = $('model').value; return true; }
    if (id === 'stability-margin' || id === 'stability-weight') {
      const margin = readNumber($('stability-margin'));
      const weight = readNumber($('stability-weight'));
      if (!Number.isFinite(margin) || !Number.isFinite(weight)) return false;
      c.stability = { marginRad: margin * DEG, weightNmPerRad: weight };
      return true;
    }
    return true;
  }

  function onControl(event) {
    const id = event.target.id;
    if (id === 'force-scale') { draw(); return; }
    if (id === 'batch-file') return;
    if (id === 'token') { schedule(); return; }
    if (!applyControl(id)) {
      state.seq++; // the answer in flight, if any, is no longer the controls'
      clearTimeout(state.timer);
      setStatus('invalid', 'enter a number');
      return;
    }
    schedule();
  }

  // ---------------------------------------------------------------------------------------------
  // Requests

  function setStatus(kind, text) {
    const s = $('status');
    s.dataset.state = kind;
    s.textContent = text;
  }

  // Every change gets a new number; an answer is shown only when no change came after its request.
  function schedule() {
    state.seq++;
    clearTimeout(state.timer);
    setStatus('pending', 'updating ...');
    state.timer = setTimeout(send, DEBOUNCE_MS);
  }

  async function postJson(path, body) {
    const headers = { 'Content-Type': 'application/json', 'Accept': 'application/json' };
    const token = $('token').value.trim();
    if (token) headers.Authorization = `Bearer ${token}`;
    const response = await fetch(path, { method: 'POST', headers, body: JSON.stringify(body) });
    const text = await response.text();
    let json = null;
    try { json = text ? JSON.parse(text) : null; } catch (e) { json = null; }
    if (!response.ok) {
      const message = json && json.message ? json.message : `HTTP ${response.status} ${response.statusText}: ${text.slice(0, 500)}`;
      const error = new Error(message);
      error.status = response.status;
      error.code = json && json.code;
      error.details = json && json.details;
      throw error;
    }
    if (json === null) throw new Error(`the server answered ${path} with no JSON`);
    return json;
  }

  // The request for the condition shown: PredictGrasp alone, or a batch's condition through
  // EvaluateConditions (one condition; the whole batch with this one in its place when the batch
  // uses the average posture, which depends on every condition).
  function currentRequest() {
    if (!state.batch) return { path: '/v1/grasp:predict', body: { condition: state.condition }, pick: null };
    const b = state.batch.request;
    const i = state.batch.index;
    const options = Object.assign({}, b.options || {});
    const one = { id: b.conditions[i].id || '', condition: state.condition };
    if (state.observed) one.observed = state.observed;
    if (enumName(options.postureMode, ['POSTURE_MODE_UNSPECIFIED', 'POSTURE_MODE_PER_CONDITION', 'POSTURE_MODE_AVERAGE']) === 'POSTURE_MODE_AVERAGE') {
      const conditions = b.conditions.slice();
      conditions[i] = one;
      options.includeJointPositions = true;
      return { path: '/v1/grasp:evaluate', body: { conditions, options }, pick: i };
    }
    const body = { conditions: [one], options: { includeJointPositions: true } };
    if (options.angleMode !== undefined) body.options.angleMode = options.angleMode;
    return { path: '/v1/grasp:evaluate', body, pick: 0 };
  }

  async function send() {
    const seq = state.seq;
    const request = currentRequest();
    window.graspViewer.lastRequest = request;
    setStatus('pending', 'updating ...');
    let answer = null;
    let error = null;
    try {
      const json = await postJson(request.path, request.body);
      if (request.pick === null) {
        answer = { prediction: json.prediction, angularErrors: null };
      } else {
        const result = json.results[request.pick];
        if (result.status && result.status.code) {
          error = new Error(result.status.message || `status ${result.status.code}`);
          error.code = result.status.code;
        } else {
          answer = { prediction: result.prediction, angularErrors: result.angularErrors || {} };
        }
      }
    } catch (e) {
      error = e;
    }
    if (seq !== state.seq) return; // a later change is on its way: its answer will be shown
    $('status').dataset.seq = String(seq);
    if (error) {
      showError(error);
      state.answer = null;
      showAnswer();
      setStatus('error', `error (request ${seq})`);
    } else {
      showError(null);
      state.answer = answer;
      showAnswer();
      setStatus('ok', `request ${seq} answered`);
    }
    draw();
  }

  function showError(error) {
    const box = $('error');
    if (!error) { box.hidden = true; box.textContent = ''; delete box.dataset.code; return; }
    box.hidden = false;
    box.textContent = error.message;
    if (error.code !== undefined && error.code !== null) box.dataset.code = String(error.code);
    else delete box.dataset.code;
  }

  // ---------------------------------------------------------------------------------------------
  // Numbers

  function get(object, path) {
    let x = object;
    for (const part of path) {
      if (x === undefined || x === null) return undefined;
      x = x[part];
    }
    return x;
  }

  // Puts `value` (SI, as received) into `el`: data-value holds it exactly, the text shows it times
  // `scale` to `digits` decimals with `unit`; '-' when it is absent.
  function setNumber(el, field, value, digits, unit, scale) {
    el.dataset.field = field;
    if (value === undefined || value === null || value === '') {
      el.removeAttribute('data-value');
      el.textContent = '-';
      return;
    }
    const x = typeof value === 'string' ? Number(value) : value; // "NaN", "Infinity" in proto3 JSON
    el.dataset.value = String(value);
    el.textContent = `${(x * (scale || 1)).toFixed(digits)} ${unit}`;
  }

  function setBool(el, field, value, yes, no) {
    el.dataset.field = field;
    if (value === undefined || value === null) { el.removeAttribute('data-value'); el.textContent = '-'; el.className = ''; return; }
    el.dataset.value = String(!!value);
    el.textContent = value ? yes : no;
    el.className = value ? 'yes' : 'no';
  }

  const CELLS = ['fx', 'fy', 'fz', 'ix', 'iy', 'iz', 'fn', 'fm', 'am', 'push', 'cone'];
  const OBSERVED_CELLS = ['ox', 'oy', 'oz', 'err'];

  function buildTable() {
    for (const [body, cells] of [[$('finger-rows'), CELLS], [$('observed-rows'), OBSERVED_CELLS]]) {
      for (const f of FINGERS) {
        const tr = document.createElement('tr');
        tr.className = f;
        const name = document.createElement('td');
        name.textContent = f;
        tr.appendChild(name);
        for (const cell of cells) {
          const td = document.createElement('td');
          td.id = `${f}-${cell}`;
          td.textContent = '-';
          tr.appendChild(td);
        }
        body.appendChild(tr);
      }
    }
  }

  function showAnswer() {
    const a = state.answer || {};
    const p = a.prediction || null;
    FINGERS.forEach((f, i) => {
      const fp = p ? p.fingers[i] : undefined;
      const base = `prediction.fingers[${i}]`;
      ['x', 'y', 'z'].forEach((axis) => {
        setNumber($(`${f}-f${axis}`), `${base}.forceN.${axis}`, get(fp, ['forceN', axis]), 4, 'N');
        setNumber($(`${f}-i${axis}`), `${base}.internalForceN.${axis}`, get(fp, ['internalForceN', axis]), 4, 'N');
        const observed = state.observed && state.observed.forcesN ? state.observed.forcesN[i] : undefined;
        setNumber($(`${f}-o${axis}`), `observed.forcesN[${i}].${axis}`, observed ? (observed[axis] || 0) : undefined, 4, 'N');
      });
      setNumber($(`${f}-fn`), `${base}.constraints.normalForceN`, get(fp, ['constraints', 'normalForceN']), 4, 'N');
      setNumber($(`${f}-fm`), `${base}.constraints.frictionMarginN`, get(fp, ['constraints', 'frictionMarginN']), 4, 'N');
      setNumber($(`${f}-am`), `${base}.constraints.frictionAngleMarginRad`,
        get(fp, ['constraints', 'frictionAngleMarginRad']), 2, 'deg', 1 / DEG);
      setBool($(`${f}-push`), `${base}.constraints.unilateralHolds`, get(fp, ['constraints', 'unilateralHolds']), 'yes', 'no');
      setBool($(`${f}-cone`), `${base}.constraints.frictionHolds`, get(fp, ['constraints', 'frictionHolds']), 'yes', 'no');
      setNumber($(`${f}-err`), `angularErrors.${ERROR_FIELD[i]}`, a.angularErrors ? a.angularErrors[ERROR_FIELD[i]] : undefined,
        2, 'deg', 1 / DEG);
    });
    $('observed-table').hidden = !state.batch;

    setBool($('stable'), 'prediction.stable', p ? p.stable : undefined, 'yes: every finger pushes inside its cone', 'no');
    setNumber($('grip-out'), 'prediction.gripForceN', p ? p.gripForceN : undefined, 4, 'N');
    setNumber($('cost-out'), 'prediction.costNm', p ? p.costNm : undefined, 6, 'N m');
    const focus = $('focus-out');
    focus.textContent = '';
    if (!p) focus.textContent = '-';
    else if (!p.focus || !p.focus.defined) focus.textContent = 'undefined';
    else {
      for (const axis of ['x', 'y', 'z']) {
        const span = document.createElement('span');
        setNumber(span, `prediction.focus.positionM.${axis}`, p.focus.positionM[axis] || 0, 2, 'mm', 1000);
        focus.appendChild(document.createTextNode(`${axis} `));
        focus.appendChild(span);
        focus.appendChild(document.createTextNode('  '));
      }
    }
    $('model-out').textContent = p ? p.model : '-';
    $('solver-out').textContent = p ? `${p.solverStatus}, ${p.evaluations} evaluations${p.solverMessage ? ': ' + p.solverMessage : ''}` : '-';
    const warnings = $('warnings');
    warnings.textContent = '';
    for (const w of (p && p.warnings) || []) {
      const li = document.createElement('li');
      li.textContent = `${w.reason}${w.field ? ' (' + w.field + ')' : ''}: ${w.message}`;
      warnings.appendChild(li);
    }
  }

  // ---------------------------------------------------------------------------------------------
  // Batches

  function loadBatchText(text, name) {
    let request;
    try {
      request = camelKeys(JSON.parse(text));
    } catch (e) {
      showError(new Error(`${name}: not JSON: ${e.message}`));
      return;
    }
    if (!request || !Array.isArray(request.conditions) || request.conditions.length === 0) {
      showError(new Error(`${name}: no "conditions" list (the format of data/example-batch.json)`));
      return;
    }
    state.batch = { request, index: 0, name };
    summariseBatch();
    showBatchCondition(0);
  }

  // The whole batch once, for its summary (the mean angular errors per finger).
  async function summariseBatch() {
    const batch = state.batch;
    const box = $('batch');
    box.dataset.state = 'pending';
    $('batch-summary').hidden = true;
    $('batch-counts').textContent = 'evaluating the batch ...';
    try {
      const json = await postJson('/v1/grasp:evaluate', { conditions: batch.request.conditions, options: batch.request.options || {} });
      if (state.batch !== batch) return;
      const s = json.summary || {};
      const rows = $('batch-summary-rows');
      rows.textContent = '';
      const stats = [...FINGERS.map((f, i) => [f, (s.perFinger || [])[i], `summary.perFinger[${i}]`]), ['all', s.overall, 'summary.overall']];
      for (const [label, st, field] of stats) {
        const tr = document.createElement('tr');
        const th = document.createElement('th');
        th.textContent = label;
        tr.appendChild(th);
        const mean = document.createElement('td');
        const sd = document.createElement('td');
        const n = document.createElement('td');
        setNumber(mean, `${field}.meanRad`, st ? st.meanRad : undefined, 2, 'deg', 1 / DEG);
        setNumber(sd, `${field}.sdRad`, st ? st.sdRad : undefined, 2, 'deg', 1 / DEG);
        n.textContent = st ? String(st.count || 0) : '-';
        tr.append(mean, sd, n);
        rows.appendChild(tr);
      }
      $('batch-summary').hidden = false;
      $('batch-counts').textContent = `${s.solvedCount || 0} solved, ${s.stableCount || 0} stable, ${s.failedCount || 0} failed`;
      box.dataset.state = 'ok';
    } catch (e) {
      if (state.batch !== batch) return;
      $('batch-counts').textContent = `the batch's evaluation failed: ${e.message}`;
      box.dataset.state = 'error';
    }
  }

  function showBatchCondition(index) {
    const b = state.batch;
    const n = b.request.conditions.length;
    b.index = Math.max(0, Math.min(n - 1, index));
    const bc = b.request.conditions[b.index];
    state.condition = effectiveCondition(bc, b.request.options);
    state.observed = bc.observed && bc.observed.forcesN ? copy(bc.observed) : null;
    $('batch-position').textContent = `${b.name}: condition ${b.index + 1} of ${n}${bc.id ? ': ' + bc.id : ''}` +
      (state.observed ? '' : ' (no observed forces)');
    $('prev').disabled = b.index === 0;
    $('next').disabled = b.index === n - 1;
    $('unload').disabled = false;
    fillControls();
    needsFit = true;
    schedule();
  }

  function unloadBatch() {
    state.batch = null;
    state.observed = null;
    $('batch-position').textContent = 'no batch loaded';
    $('batch-summary').hidden = true;
    $('batch-counts').textContent = '';
    $('prev').disabled = $('next').disabled = $('unload').disabled = true;
    $('batch-file').value = '';
    schedule();
  }

  // ---------------------------------------------------------------------------------------------
  // The 3-D scene, in mm in the object frame O (z up)

  let renderer = null;
  let scene = null;
  let camera = null;
  let controls = null;
  let dynamic = null;
  let needsFit = true;

  function initScene() {
    const box = $('scene');
    try {
      renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      renderer = null;
      showError(new Error(`no 3-D view: WebGL is not available in this browser (${e.message}); the numbers below still update`));
      return;
    }
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setClearColor(0xffffff, 1);
    box.appendChild(renderer.domElement);
    scene = new THREE.Scene();
    camera = new THREE.PerspectiveCamera(40, 1, 1, 5000);
    camera.up.set(0, 0, 1);
    camera.position.set(120, -220, 200);
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.addEventListener('change', render);
    scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(100, -150, 300);
    scene.add(sun);
    scene.add(new THREE.AxesHelper(20));
    dynamic = new THREE.Group();
    scene.add(dynamic);
    const resize = () => {
      const w = Math.max(1, box.clientWidth);
      const h = Math.max(1, box.clientHeight);
      renderer.setSize(w, h);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      render();
    };
    if (window.ResizeObserver) new ResizeObserver(resize).observe(box);
    window.addEventListener('resize', resize);
    resize();
  }

  function render() { if (renderer) renderer.render(scene, camera); }

  function v3(p, scale) { return new THREE.Vector3((p.x || 0) * scale, (p.y || 0) * scale, (p.z || 0) * scale); }

  function clearGroup(group) {
    while (group.children.length) {
      const child = group.children.pop();
      child.traverse((o) => {
        if (o.geometry) o.geometry.dispose();
        if (o.material) o.material.dispose();
      });
    }
  }

  const UP = new THREE.Vector3(0, 1, 0);

  // A solid arrow (cylinder and cone) from `from` to `to`, mm.
  function solidArrow(from, to, color, radius) {
    const group = new THREE.Group();
    const d = new THREE.Vector3().subVectors(to, from);
    const length = d.length();
    if (length < 1e-6) return group;
    const head = Math.min(0.35 * length, 6 * radius / 1.2);
    const material = new THREE.MeshLambertMaterial({ color });
    const shaft = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length - head, 12), material);
    shaft.position.set(0, (length - head) / 2, 0);
    const cone = new THREE.Mesh(new THREE.ConeGeometry(2.4 * radius, head, 16), material.clone());
    cone.position.set(0, length - head / 2, 0);
    group.add(shaft, cone);
    group.position.copy(from);
    group.quaternion.setFromUnitVectors(UP, d.clone().normalize());
    return group;
  }

  // A line arrow (solid or dashed) from `from` to `to`, mm.
  function lineArrow(from, to, color, dashed) {
    const group = new THREE.Group();
    const d = new THREE.Vector3().subVectors(to, from);
    const length = d.length();
    if (length < 1e-6) return group;
    const head = Math.min(0.3 * length, 4);
    const dir = d.clone().normalize();
    const end = to.clone().addScaledVector(dir, -head);
    const geometry = new THREE.BufferGeometry().setFromPoints([from, end]);
    const material = dashed ? new THREE.LineDashedMaterial({ color, dashSize: 2.5, gapSize: 1.5 })
      : new THREE.LineBasicMaterial({ color });
    const line = new THREE.Line(geometry, material);
    if (dashed) line.computeLineDistances();
    const cone = new THREE.Mesh(new THREE.ConeGeometry(1.2, head, 12), new THREE.MeshBasicMaterial({ color }));
    cone.position.copy(to).addScaledVector(dir, -head / 2);
    cone.quaternion.setFromUnitVectors(UP, dir);
    group.add(line, cone);
    return group;
  }

  // A dashed solid arrow (short cylinders and a cone) from `from` to `to`, mm: observed forces.
  function dashedArrow(from, to, color, radius) {
    const group = new THREE.Group();
    const d = new THREE.Vector3().subVectors(to, from);
    const length = d.length();
    if (length < 1e-6) return group;
    const head = Math.min(0.35 * length, 5 * radius);
    const material = new THREE.MeshLambertMaterial({ color });
    const dash = 2.5;
    const gap = 1.5;
    for (let s = 0; s < length - head; s += dash + gap) {
      const l = Math.min(dash, length - head - s);
      const piece = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, l, 8), material);
      piece.position.set(0, s + l / 2, 0);
      group.add(piece);
    }
    const cone = new THREE.Mesh(new THREE.ConeGeometry(2.2 * radius, head, 12), material);
    cone.position.set(0, length - head / 2, 0);
    group.add(cone);
    group.position.copy(from);
    group.quaternion.setFromUnitVectors(UP, d.clone().normalize());
    return group;
  }

  // Drawn over the hand and the cones (the forces would often hide inside a finger).
  function onTop(object) {
    object.traverse((o) => {
      if (o.material) o.material.depthTest = false;
      o.renderOrder = 10;
    });
    return object;
  }

  // A cylinder from a to b (a finger segment), mm.
  function segment(a, b, radius, material) {
    const d = new THREE.Vector3().subVectors(b, a);
    const length = d.length();
    const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, Math.max(length, 1e-6), 12), material);
    mesh.position.copy(a).addScaledVector(d, 0.5);
    if (length > 1e-9) mesh.quaternion.setFromUnitVectors(UP, d.normalize());
    return mesh;
  }

  function forceScale() {
    const s = Number($('force-scale').value);
    const scale = Number.isFinite(s) && s > 0 ? s : 10;
    $('scale-text').textContent = `${scale} mm per N`;
    return scale;
  }

  function draw() {
    if (!renderer) return;
    clearGroup(dynamic);
    const scale = forceScale();
    const contacts = (state.condition.contacts || []).map((k) => ({
      p: v3(k.positionM || {}, 1000), n: v3(k.normal || {}, 1).normalize(), mu: k.frictionCoefficient || 0 }));
    const p = state.answer ? state.answer.prediction : null;
    const points = contacts.map((k) => k.p);

    // The contact plane: a translucent square through the three contacts.
    if (contacts.length === 3) {
      const [a, b, c] = points;
      const normal = new THREE.Vector3().crossVectors(new THREE.Vector3().subVectors(b, a), new THREE.Vector3().subVectors(c, a));
      if (normal.length() > 1e-9) {
        normal.normalize();
        const centre = new THREE.Vector3().add(a).add(b).add(c).multiplyScalar(1 / 3);
        const size = Math.max(100, 3 * Math.max(...points.map((q) => q.distanceTo(centre))));
        const plane = new THREE.Mesh(new THREE.PlaneGeometry(size, size),
          new THREE.MeshBasicMaterial({ color: 0x8899aa, transparent: true, opacity: 0.18, side: THREE.DoubleSide, depthWrite: false }));
        plane.position.copy(centre);
        plane.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), normal);
        dynamic.add(plane);
        const edges = new THREE.LineSegments(new THREE.EdgesGeometry(plane.geometry), new THREE.LineBasicMaterial({ color: 0x8899aa }));
        edges.position.copy(plane.position);
        edges.quaternion.copy(plane.quaternion);
        dynamic.add(edges);
      }
    }

    contacts.forEach((k, i) => {
      const f = FINGERS[i];
      const disc = new THREE.Mesh(new THREE.CircleGeometry(3.5, 32),
        new THREE.MeshBasicMaterial({ color: COLOR[f], side: THREE.DoubleSide }));
      disc.position.copy(k.p);
      disc.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), k.n);
      dynamic.add(disc);
      dynamic.add(new THREE.ArrowHelper(k.n, k.p, 14, COLOR[f], 4, 2.5));
      // The friction cone: apex at the contact, opening along -n (the finger's side), half-angle atan(mu).
      const h = 12;
      const cone = new THREE.Mesh(new THREE.ConeGeometry(h * k.mu, h, 32, 1, true),
        new THREE.MeshBasicMaterial({ color: COLOR[f], transparent: true, opacity: 0.14, side: THREE.DoubleSide, depthWrite: false }));
      cone.geometry.translate(0, -h / 2, 0); // apex at the origin, base at -h along y
      cone.position.copy(k.p);
      cone.quaternion.setFromUnitVectors(UP, k.n);
      dynamic.add(cone);
      const rim = new THREE.LineSegments(new THREE.EdgesGeometry(cone.geometry, 30), new THREE.LineBasicMaterial({ color: LIGHT[f] }));
      rim.position.copy(k.p);
      rim.quaternion.copy(cone.quaternion);
      dynamic.add(rim);
    });

    if (p) {
      // The hand: each finger's segments through its joint positions (joints 1..4, fingertip).
      const bases = [];
      p.fingers.forEach((fp, i) => {
        const f = FINGERS[i];
        const joints = (fp.jointPositionsM || []).map((q) => v3(q, 1000));
        const material = new THREE.MeshLambertMaterial({ color: COLOR[f], transparent: true, opacity: 0.6 });
        for (let j = 0; j + 1 < joints.length; j++) dynamic.add(segment(joints[j], joints[j + 1], 1.8, material));
        for (const q of joints) {
          const ball = new THREE.Mesh(new THREE.SphereGeometry(2.4, 12, 8), material);
          ball.position.copy(q);
          dynamic.add(ball);
        }
        if (joints.length) bases.push(joints[0]);
      });
      if (bases.length === 3) {
        dynamic.add(new THREE.LineLoop(new THREE.BufferGeometry().setFromPoints(bases), new THREE.LineBasicMaterial({ color: 0x777777 })));
      }
      // The forces, as pushes ending at the contacts.
      p.fingers.forEach((fp, i) => {
        if (i >= contacts.length) return;
        const f = FINGERS[i];
        const at = contacts[i].p;
        const total = v3(fp.forceN || {}, scale);
        dynamic.add(onTop(solidArrow(at.clone().sub(total), at, COLOR[f], 0.9)));
        const internal = v3(fp.internalForceN || {}, scale);
        dynamic.add(onTop(lineArrow(at.clone().sub(internal), at, LIGHT[f], false)));
      });
      if (p.focus && p.focus.defined) {
        const focus = v3(p.focus.positionM || {}, 1000);
        const ball = new THREE.Mesh(new THREE.SphereGeometry(2.2, 16, 12), new THREE.MeshLambertMaterial({ color: 0x111111 }));
        ball.position.copy(focus);
        dynamic.add(ball);
        for (const k of contacts) {
          const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints([k.p, focus]),
            new THREE.LineDashedMaterial({ color: 0x999999, dashSize: 1, gapSize: 2 }));
          line.computeLineDistances();
          dynamic.add(line);
        }
      }
    }
    if (state.observed && state.observed.forcesN) {
      state.observed.forcesN.forEach((o, i) => {
        if (i >= contacts.length) return;
        const at = contacts[i].p;
        dynamic.add(onTop(dashedArrow(at.clone().sub(v3(o, scale)), at, DARK[FINGERS[i]], 0.7)));
      });
    }
    if (needsFit && p) { fitView(); needsFit = false; }
    render();
  }

  // Frames the contacts and the hand.
  function fitView() {
    if (!renderer) return;
    const box = new THREE.Box3();
    for (const k of state.condition.contacts || []) box.expandByPoint(v3(k.positionM || {}, 1000));
    const p = state.answer ? state.answer.prediction : null;
    if (p) {
      const scale = forceScale();
      p.fingers.forEach((fp, i) => {
        for (const q of fp.jointPositionsM || []) box.expandByPoint(v3(q, 1000));
        const k = (state.condition.contacts || [])[i];
        if (k) box.expandByPoint(v3(k.positionM || {}, 1000).sub(v3(fp.forceN || {}, scale)));
      });
      if (p.focus && p.focus.defined) box.expandByPoint(v3(p.focus.positionM || {}, 1000));
    }
    if (box.isEmpty()) return;
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(40, box.getSize(new THREE.Vector3()).length() / 2);
    const distance = radius / Math.sin((camera.fov / 2) * DEG);
    controls.target.copy(centre);
    camera.position.copy(centre).add(new THREE.Vector3(0.35, -0.7, 1.1).normalize().multiplyScalar(distance));
    camera.near = distance / 100;
    camera.far = distance * 100;
    camera.updateProjectionMatrix();
    controls.update();
    render();
  }

  // ---------------------------------------------------------------------------------------------
  // Start

  function start() {
    buildControls();
    buildTable();
    fillControls();
    showAnswer();
    initScene();
    const panel = $('panel');
    panel.addEventListener('input', onControl);
    panel.addEventListener('change', onControl);
    $('batch-file').addEventListener('change', (event) => {
      const file = event.target.files && event.target.files[0];
      if (!file) return;
      const reader = new FileReader();
      reader.onload = () => loadBatchText(String(reader.result), file.name);
      reader.onerror = () => showError(new Error(`${file.name}: cannot be read`));
      reader.readAsText(file);
    });
    $('prev').addEventListener('click', () => state.batch && showBatchCondition(state.batch.index - 1));
    $('next').addEventListener('click', () => state.batch && showBatchCondition(state.batch.index + 1));
    $('unload').addEventListener('click', unloadBatch);
    $('fit-view').addEventListener('click', fitView);
    schedule();
  }

  // For tests and the console: the state, the last request sent, and a way to load a batch's text.
  window.graspViewer = { state, lastRequest: null, loadBatchText, webgl: () => renderer !== null };

  if (typeof THREE === 'undefined' || !THREE.OrbitControls) {
    document.addEventListener('DOMContentLoaded', () =>
      showError(new Error('three.js did not load (/vendor/three/three.min.js, /vendor/three/OrbitControls.js)')));
    return;
  }
  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', start);
  else start();
})();

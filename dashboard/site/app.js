// The armbench dashboard: one page per view (leaderboard, runs, run, studies, study, history),
// routed by the URL's hash, each drawn from the JSON API (docs/dashboard.md). Text goes in by
// textContent only; charts are Chart.js's (Debian's libjs-chart.js, served as /chart.js).
'use strict';

const main = document.getElementById('main');
let tables = null;         // /api/tables: the law palette and the metric table
let liveCharts = [];       // the page's charts, destroyed when the page changes

// ---- helpers -------------------------------------------------------------------------------

function el(tag, attrs, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null) continue;
    if (key === 'class') node.className = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value);
  }
  for (const child of children.flat()) {
    if (child === undefined || child === null) continue;
    node.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return node;
}

async function api(path, params) {
  const query = new URLSearchParams();
  for (const [key, value] of Object.entries(params || {})) {
    for (const v of [].concat(value)) if (v !== undefined && v !== '') query.append(key, v);
  }
  const text = query.toString();
  const response = await fetch(path + (text ? '?' + text : ''));
  const body = await response.json();
  if (!response.ok) throw new Error(body.error ? body.error.message : 'HTTP ' + response.status);
  return body;
}

function fmt(v) {
  if (v === null || v === undefined) return '–';
  if (v === 0) return '0';
  const a = Math.abs(v);
  return a >= 1e5 || a < 1e-3 ? v.toExponential(3) : Number(v.toPrecision(4)).toString();
}

function lawStyle(law) {
  const row = tables.laws.find((s) => s.law === law);
  return row || tables.unknown_law;
}

function swatch(law) {
  const box = el('span', {class: 'swatch'});
  box.style.background = lawStyle(law).color;
  return box;
}

function dash(style, width) { return style.dash.map((d) => d * width); }

function runLink(id, text) { return el('a', {href: '#/run/' + encodeURIComponent(id)}, text || id); }

function reasonCell(reason) { return el('td', {class: reason}, reason); }

function table(head, rows) {
  const thead = head.length === 0 ? null : el('thead', {}, el('tr', {}, head.map((h) =>
      h instanceof Node ? h : el('th', {}, h))));
  return el('div', {class: 'scroll'}, el('table', {}, thead, el('tbody', {}, rows)));
}

function showError(error) {
  main.append(el('div', {class: 'error', role: 'alert'}, error.message || String(error)));
}

// A filter form: fields [{name, label, options?}], values from `params`; submit re-routes.
function filterForm(page, fields, params) {
  const form = el('form', {class: 'filters'});
  for (const f of fields) {
    let input;
    if (f.options) {
      input = el('select', {name: f.name},
                 f.options.map((o) => el('option', {value: o}, o === '' ? '(any)' : o)));
    } else {
      input = el('input', {name: f.name, placeholder: f.placeholder || ''});
    }
    input.value = params.get(f.name) || f.default || '';
    form.append(el('label', {}, f.label, input));
  }
  form.append(el('button', {type: 'submit'}, 'Apply'));
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    const query = new URLSearchParams();
    for (const f of fields) {
      const value = form.elements[f.name].value.trim();
      if (value) query.set(f.name, value);
    }
    location.hash = '#/' + page + (query.toString() ? '?' + query : '');
  });
  return form;
}

function filterParams(params, names) {
  const out = {};
  for (const name of names) if (params.get(name)) out[name] = params.get(name);
  return out;
}

// ---- charts ----------------------------------------------------------------------------------

// What every chart of the run page shares: the time cursor, the fault marks and the drag
// selection that zooms (a re-query of the samples over the window, reduced per pixel).
const runView = {cursor: null, faults: [], selection: null, charts: []};

const marks = {
  id: 'armbenchMarks',
  afterDatasetsDraw(chart) {
    const {ctx, chartArea: area, scales: {x}} = chart;
    ctx.save();
    ctx.lineWidth = 1;
    ctx.setLineDash([4, 3]);
    ctx.strokeStyle = '#b00020';
    for (const t of runView.faults) {
      const px = x.getPixelForValue(t);
      if (px < area.left || px > area.right) continue;
      ctx.beginPath(); ctx.moveTo(px, area.top); ctx.lineTo(px, area.bottom); ctx.stroke();
    }
    ctx.setLineDash([]);
    if (runView.cursor !== null) {
      const px = x.getPixelForValue(runView.cursor);
      if (px >= area.left && px <= area.right) {
        ctx.strokeStyle = '#444';
        ctx.beginPath(); ctx.moveTo(px, area.top); ctx.lineTo(px, area.bottom); ctx.stroke();
      }
    }
    const sel = runView.selection;
    if (sel && sel.chart === chart) {
      ctx.fillStyle = 'rgba(11, 92, 173, 0.15)';
      ctx.fillRect(Math.min(sel.from, sel.to), area.top, Math.abs(sel.to - sel.from),
                   area.bottom - area.top);
    }
    ctx.restore();
  },
};

function lineOptions(xTitle, yTitle, extra) {
  return Object.assign({
    animation: false,
    responsive: true,
    maintainAspectRatio: false,
    parsing: false,
    normalized: true,
    interaction: {mode: 'nearest', axis: 'x', intersect: false},
    scales: {
      x: {type: 'linear', title: {display: !!xTitle, text: xTitle}},
      y: {title: {display: !!yTitle, text: yTitle}},
    },
    plugins: {legend: {labels: {boxWidth: 12}}, tooltip: {enabled: true}},
  }, extra || {});
}

function addChart(container, title, config) {
  const canvas = el('canvas', {role: 'img', 'aria-label': title});
  container.append(el('div', {class: 'chart'}, el('h3', {}, title),
                      el('div', {class: 'canvas-box'}, canvas)));
  const chart = new Chart(canvas, config);
  liveCharts.push(chart);
  return chart;
}

const jointColors = ['#0072b2', '#d55e00', '#009e73', '#cc79a7', '#e69f00', '#56b4e9',
                     '#8c564b', '#666666'];

function points(t, v) {
  const out = new Array(t.length);
  for (let i = 0; i < t.length; ++i) out[i] = {x: t[i], y: v[i]};
  return out;
}

// ---- pages -----------------------------------------------------------------------------------

async function leaderboardPage(params) {
  main.append(el('h1', {}, 'Leaderboard'),
              el('p', {class: 'muted'}, 'Each law’s latest run per preset; ↓ lower is better, ' +
                 'the best completed run of a row in bold.'),
              filterForm('leaderboard', [
                {name: 'preset', label: 'preset'},
                {name: 'tag', label: 'tag', placeholder: 'KEY=VALUE'},
                {name: 'commit', label: 'commit'}], params));
  const board = await api('/api/leaderboard', filterParams(params, ['preset', 'tag', 'commit']));
  if (board.presets.length === 0) main.append(el('p', {}, 'No stored run matches.'));
  for (const preset of board.presets) {
    const head = [el('th', {}, 'metric'), el('th', {}, 'unit')].concat(preset.laws.map((law) =>
        el('th', {}, swatch(law.law), runLink(law.run_id, law.law),
           law.reason !== 'completed' ? el('span', {class: law.reason}, ' (' + law.reason + ')')
                                      : null)));
    const rows = preset.metrics.map((m) => el('tr', {},
        el('td', {title: m.definition}, m.name + (m.lower_is_better ? ' ↓' : '')),
        el('td', {}, m.unit),
        m.values.map((v, i) => el('td', {class: 'num' + (m.best === i ? ' best' : '')},
                                  fmt(v)))));
    main.append(el('h2', {}, preset.preset || '(inline scene)'),
                el('p', {class: 'muted'}, preset.laws.map((l) => l.law + ': ' + l.start_time +
                                                          ' @ ' + l.commit).join(' · ')),
                table(head, rows));
  }
  if (board.truncated) main.append(el('p', {class: 'muted'}, 'Only the newest runs were read.'));
}

const runFilters = [
  {name: 'preset', label: 'preset'}, {name: 'controller', label: 'controller'},
  {name: 'label', label: 'label'}, {name: 'tag', label: 'tag', placeholder: 'KEY=VALUE'},
  {name: 'reason', label: 'end', options: ['', 'completed', 'diverged', 'cancelled']},
  {name: 'since', label: 'since (UTC)', placeholder: '2026-12-25T00:00:00Z'},
  {name: 'until', label: 'until (UTC)'}];

async function runsPage(params) {
  main.append(el('h1', {}, 'Runs'), filterForm('runs', runFilters, params));
  const query = filterParams(params, runFilters.map((f) => f.name).concat(['page_token']));
  query.page_size = 50;
  const page = await api('/api/runs', query);
  const rows = page.runs.map((r) => el('tr', {},
      el('td', {}, runLink(r.run_id)), el('td', {}, r.start_time), el('td', {}, r.preset),
      el('td', {}, swatch(r.controller), r.controller), el('td', {}, r.label),
      reasonCell(r.reason), el('td', {}, r.commit), el('td', {}, r.group),
      el('td', {class: 'num'}, fmt(r.metrics.rms_e))));
  main.append(table(['run', 'start (UTC)', 'preset', 'controller', 'label', 'end', 'commit',
                     'group', 'rms_e'], rows));
  const bar = el('div', {class: 'toolbar'});
  if (params.get('page_token')) {
    const first = new URLSearchParams(params);
    first.delete('page_token');
    bar.append(el('a', {href: '#/runs?' + first}, 'First page'));
  }
  if (page.next_page_token) {
    const next = new URLSearchParams(params);
    next.set('page_token', page.next_page_token);
    bar.append(el('a', {href: '#/runs?' + next}, 'Next page'));
  }
  if (page.runs.length === 0) main.append(el('p', {}, 'No stored run matches.'));
  main.append(bar);
}

// The run page's charts: q with q_d, then every other recorded signal, u and u_a with their
// envelope bands.
function chartGroups(samples) {
  const groups = new Map();
  for (const s of samples.series) {
    const key = s.signal === 'q_ref' ? 'q' : s.signal;
    if (!groups.has(key)) groups.set(key, {series: [], bands: []});
    groups.get(key).series.push(s);
  }
  for (const b of samples.bands) if (groups.has(b.signal)) groups.get(b.signal).bands.push(b);
  return groups;
}

function datasetsOf(group) {
  const sets = [];
  for (const b of group.bands) {
    const color = jointColors[(b.joint || 0) % jointColors.length];
    const name = b.signal + (b.joint === null ? '' : b.joint + 1);
    sets.push({label: name + ' min', data: points(b.t, b.low), borderWidth: 0, pointRadius: 0,
               borderColor: color, backgroundColor: color + '33', fill: false});
    sets.push({label: name + ' max', data: points(b.t, b.high), borderWidth: 0, pointRadius: 0,
               borderColor: color, backgroundColor: color + '33', fill: '-1'});
  }
  for (const s of group.series) {
    const reference = s.signal === 'q_ref';
    const color = reference ? tables.reference.color : jointColors[(s.joint || 0) % jointColors.length];
    sets.push({
      label: (reference ? 'q_d' : s.signal) + (s.joint === null ? '' : s.joint + 1),
      data: points(s.t, s.v), borderColor: color, backgroundColor: color, pointRadius: 0,
      borderWidth: reference ? 1 : 1.5,
      borderDash: reference ? dash(tables.reference, 1) : [],
    });
  }
  return sets;
}

// A chart's width in device pixels, as .charts lays them out (columns of at least 560 px): the
// pixel columns the samples are reduced to.
function chartPixels() {
  const gap = 13;
  const columns = Math.max(1, Math.floor((main.clientWidth + gap) / (560 + gap)));
  const width = (main.clientWidth - gap * (columns - 1)) / columns;
  return Math.min(4000, Math.max(100, Math.round(width * (window.devicePixelRatio || 1))));
}

async function loadSamples(runId, t0, t1) {
  const params = {pixels: chartPixels()};
  if (t0 !== undefined) { params.t0 = t0; params.t1 = t1; }
  return api('/api/runs/' + encodeURIComponent(runId) + '/samples', params);
}

function attachZoom(chart, zoomTo) {
  const canvas = chart.canvas;
  canvas.addEventListener('mousedown', (event) => {
    runView.selection = {chart, from: event.offsetX, to: event.offsetX};
  });
  canvas.addEventListener('mousemove', (event) => {
    const x = chart.scales.x;
    runView.cursor = x.getValueForPixel(event.offsetX);
    if (runView.selection && runView.selection.chart === chart) runView.selection.to = event.offsetX;
    for (const c of runView.charts) c.draw();
  });
  canvas.addEventListener('mouseup', () => {
    const sel = runView.selection;
    runView.selection = null;
    if (!sel || sel.chart !== chart || Math.abs(sel.to - sel.from) < 5) return chart.draw();
    const x = chart.scales.x;
    const a = x.getValueForPixel(Math.min(sel.from, sel.to));
    const b = x.getValueForPixel(Math.max(sel.from, sel.to));
    zoomTo(a, b);
  });
  canvas.addEventListener('mouseleave', () => {
    runView.cursor = null;
    runView.selection = null;
    for (const c of runView.charts) c.draw();
  });
}

async function runPage(runId) {
  // The samples are fetched beside the run's facts, not after them.
  const fullSamples = loadSamples(runId).catch((error) => error);
  const run = await api('/api/runs/' + encodeURIComponent(runId));
  const e = run.entry;
  const p = run.provenance;
  const s = run.summary;
  main.append(el('h1', {}, 'Run ', e.run_id));
  const facts = [
    ['preset', e.preset || '(inline scene)'], ['controller', e.controller], ['label', e.label],
    ['end', e.reason], ['started', e.start_time], ['ended', e.end_time],
    ['simulated', fmt(s.end_time) + ' s, ' + s.steps + ' steps, ' + s.samples + ' samples'],
    ['group', e.group], ['tags', Object.entries(e.tags).map(([k, v]) => k + '=' + v).join(' ')],
    ['commit', e.commit]];
  const provenance = [
    ['armbench', p.version + ' (' + p.git_commit + ', ' + p.build_type + ', ' + p.compiler + ')'],
    ['libraries', 'Bullet ' + p.bullet_version + ', gRPC ' + p.grpc_version + ', protobuf ' +
                  p.protobuf_version + ', Eigen ' + p.eigen_version],
    ['host', p.host + ' (' + p.cpu + ')'], ['command', p.command_line],
    ['request hash', p.request_hash], ['server run', run.header.server_run_id]];
  const pairs = (list) => table([], list.filter(([, v]) => v).map(([k, v]) =>
      el('tr', {}, el('th', {}, k), el('td', {}, v))));
  const top = el('div', {class: 'grid2'}, el('div', {}, el('h2', {}, 'Run'), pairs(facts)),
                 el('div', {}, el('h2', {}, 'Provenance'), pairs(provenance)));
  main.append(top);
  if (s.cause || s.detail) {
    main.append(el('h2', {}, 'Divergence'),
                el('p', {class: 'diverged'}, (s.cause ? s.cause + ': ' : '') + s.detail));
  }
  for (const w of run.header.warnings) main.append(el('p', {class: 'muted'}, 'warning: ' + w));
  const metricRows = run.header.metrics.filter((m) => m.name in s.metrics).map((m) =>
      el('tr', {}, el('td', {title: m.definition}, m.name + (m.lower_is_better ? ' ↓' : '')),
         el('td', {class: 'num'}, fmt(s.metrics[m.name])), el('td', {}, m.unit)));
  for (const [name, why] of Object.entries(s.undefined_metrics)) {
    metricRows.push(el('tr', {}, el('td', {}, name), el('td', {}, 'undefined'), el('td', {}, why)));
  }
  const plots = el('section', {});
  main.append(el('div', {class: 'grid2'},
                 el('div', {}, el('h2', {}, 'Metrics' + (s.partial_metrics ? ' (partial run)' : '')),
                    table(['metric', 'value', 'unit'], metricRows)),
                 el('div', {}, el('h2', {}, 'Request (scenario YAML)'), el('pre', {}, run.request_yaml))),
              el('h2', {}, 'Signals'), plots);
  if (run.samples === 0) {
    plots.append(el('p', {class: 'muted'}, 'No samples stored for this run (the server keeps ' +
                    'them with --store-samples).'));
    return;
  }
  runView.faults = run.fault_times;
  runView.cursor = null;
  runView.charts = [];
  const units = new Map(run.header.signals.map((sig) => [sig.name, sig.unit]));
  const docs = new Map(run.header.signals.map((sig) => [sig.name, sig.doc]));
  const bar = el('div', {class: 'toolbar'});
  const windowText = el('span', {class: 'muted'});
  const grid = el('div', {class: 'charts'});
  plots.append(el('p', {class: 'muted'}, 'Drag across a chart to zoom; fault times dashed red.'),
               bar, grid);
  let full = null;
  let current = null;
  const draw = (samples) => {
    current = samples;
    windowText.textContent = 't ∈ [' + fmt(samples.t0) + ', ' + fmt(samples.t1) + '] s, ' +
                             samples.pixels + ' columns';
    const groups = chartGroups(samples);
    const first = runView.charts.length === 0;
    if (first) {
      for (const [name, group] of groups) {
        const title = (name === 'q' ? 'q vs q_d' : name) + (units.get(name) ? ' [' + units.get(name) + ']' : '');
        const chart = addChart(grid, title, {
          type: 'line', data: {datasets: datasetsOf(group)}, plugins: [marks],
          options: lineOptions('t [s]', docs.get(name), {
            plugins: {legend: {labels: {boxWidth: 12, filter: (item) =>
                !item.text.endsWith(' min') && !item.text.endsWith(' max')}}},
            scales: {x: {type: 'linear', min: samples.t0, max: samples.t1,
                         title: {display: true, text: 't [s]'}},
                     y: {title: {display: !!docs.get(name), text: docs.get(name)}}},
          }),
        });
        chart.$group = name;
        runView.charts.push(chart);
        attachZoom(chart, zoomTo);
      }
    }
    if (first) return;
    for (const chart of runView.charts) {
      chart.data.datasets = datasetsOf(groups.get(chart.$group));
      chart.options.scales.x.min = samples.t0;
      chart.options.scales.x.max = samples.t1;
      chart.update('none');
    }
  };
  const zoomTo = async (a, b) => {
    const lo = Math.max(full.run_t0, a);
    const hi = Math.min(full.run_t1, b);
    if (!(hi > lo)) return;
    try { draw(await loadSamples(runId, lo, hi)); } catch (error) { showError(error); }
  };
  const span = () => current.t1 - current.t0;
  bar.append(el('button', {type: 'button', onclick: () => zoomTo(current.t0 - span() / 2, current.t1 - span() / 2)}, '◀ pan'),
             el('button', {type: 'button', onclick: () => zoomTo(current.t0 + span() / 2, current.t1 + span() / 2)}, 'pan ▶'),
             el('button', {type: 'button', onclick: () => zoomTo(current.t0 + span() / 4, current.t1 - span() / 4)}, 'zoom in'),
             el('button', {type: 'button', onclick: () => zoomTo(current.t0 - span() / 2, current.t1 + span() / 2)}, 'zoom out'),
             el('button', {type: 'button', onclick: () => draw(full)}, 'reset'), windowText);
  full = await fullSamples;
  if (full instanceof Error) throw full;
  performance.mark('armbench-samples-loaded');
  draw(full);
}

async function studiesPage() {
  main.append(el('h1', {}, 'Studies'));
  const list = await api('/api/studies');
  const rows = list.studies.map((s) => el('tr', {},
      el('td', {}, el('a', {href: '#/study?group=' + encodeURIComponent(s.group)}, s.group)),
      el('td', {}, s.preset), el('td', {class: 'num'}, s.runs),
      el('td', {class: 'num' + (s.failed ? ' diverged' : '')}, s.failed),
      el('td', {}, s.variants.join(', ')), el('td', {}, s.newest)));
  main.append(table(['group', 'preset', 'runs', 'failed', 'variants', 'newest run'], rows));
  if (list.studies.length === 0) main.append(el('p', {}, 'No stored study.'));
}

// An axis of categories 0 … n-1: one tick on each (Chart.js's own would fall between them).
function indexTicks(n) {
  return (axis) => { axis.ticks = Array.from({length: n}, (_, i) => ({value: i})); };
}

// A value's colour on a light-to-dark blue scale (0: best end when lower is better).
function heat(f) {
  const stops = [[255, 247, 188], [254, 196, 79], [217, 95, 14], [102, 37, 6]];
  const x = Math.min(0.999, Math.max(0, f)) * (stops.length - 1);
  const i = Math.floor(x);
  const mix = (k) => Math.round(stops[i][k] + (stops[i + 1][k] - stops[i][k]) * (x - i));
  return 'rgb(' + mix(0) + ',' + mix(1) + ',' + mix(2) + ')';
}

async function studyPage(params) {
  const group = params.get('group');
  const study = await api('/api/study', {group});
  main.append(el('h1', {}, 'Study ', group));
  const metricNames = study.metrics.map((m) => m.name).filter((name) =>
      study.runs.some((r) => name in r.metrics));
  const metric = params.get('metric') || (metricNames.includes('rms_e') ? 'rms_e' : metricNames[0]);
  const picker = el('select', {}, metricNames.map((n) => el('option', {value: n}, n)));
  picker.value = metric;
  picker.addEventListener('change', () => {
    location.hash = '#/study?' + new URLSearchParams({group, metric: picker.value});
  });
  const failed = study.runs.filter((r) => r.reason !== 'completed');
  main.append(el('p', {}, study.runs.length + ' runs, ' + study.variants.length + ' variants, ' +
                 failed.length + ' failed; axes: ' +
                 (study.axes.map((a) => a.path).join(', ') || 'none')),
              el('div', {class: 'toolbar'}, el('label', {}, 'metric ', picker)));
  const values = study.runs.map((r) => r.metrics[metric]).filter((v) => v !== undefined);
  const lo = Math.min(...values);
  const hi = Math.max(...values);
  const grid = el('div', {class: 'charts'});
  main.append(grid);
  if (study.kind === 'grid') {
    const ax = study.axes[0];
    const ay = study.axes[1];
    for (const variant of study.variants) {
      const runs = study.runs.filter((r) => r.variant === variant);
      const data = runs.map((r) => ({
        x: ax.values.indexOf(r.point[0]), y: ay ? ay.values.indexOf(r.point[1]) : 0, run: r}));
      const cells = Math.max(ax.values.length, ay ? ay.values.length : 1);
      addChart(grid, variant + ': ' + metric + ' (failures ×)', {
        type: 'scatter',
        data: {datasets: [{
          label: metric, data,
          pointStyle: data.map((d) => d.run.reason === 'completed' ? 'rect' : 'crossRot'),
          radius: Math.max(4, 110 / cells),
          borderColor: data.map((d) => d.run.reason === 'completed' ? '#888' : '#b00020'),
          borderWidth: data.map((d) => d.run.reason === 'completed' ? 0.5 : 2),
          backgroundColor: data.map((d) => {
            const v = d.run.metrics[metric];
            return v === undefined ? '#ccc' : heat(hi > lo ? (v - lo) / (hi - lo) : 0.5);
          }),
        }]},
        options: lineOptions(ax.path, ay ? ay.path : '', {
          parsing: true,
          scales: {
            x: {type: 'linear', min: -0.5, max: ax.values.length - 0.5, offset: false,
                title: {display: true, text: ax.path}, afterBuildTicks: indexTicks(ax.values.length),
                ticks: {callback: (v) => fmt(ax.values[v])}},
            y: {type: 'linear', min: -0.5, max: (ay ? ay.values.length : 1) - 0.5,
                title: {display: !!ay, text: ay ? ay.path : ''},
                afterBuildTicks: indexTicks(ay ? ay.values.length : 1),
                ticks: {callback: (v) => ay ? fmt(ay.values[v]) : ''}},
          },
          plugins: {legend: {display: false}, tooltip: {callbacks: {label: (item) =>
              item.raw.run.variant + ' ' + item.raw.run.point.map(fmt).join(', ') + ': ' +
              fmt(item.raw.run.metrics[metric]) + ' (' + item.raw.run.reason + ')'}}},
          onClick: (event, items) => {
            if (items.length) location.hash = '#/run/' + encodeURIComponent(data[items[0].index].run.run_id);
          },
        }),
      });
    }
    main.append(el('p', {class: 'muted'}, 'colour: ' + metric + ' from ' + fmt(lo) + ' (light) to ' +
                   fmt(hi) + ' (dark)'));
  }
  {
    // The empirical CDF of the metric per variant: a Monte Carlo's picture, and a grid's spread.
    const datasets = study.variants.map((variant, i) => {
      const vs = study.runs.filter((r) => r.variant === variant && metric in r.metrics)
          .map((r) => r.metrics[metric]).sort((a, b) => a - b);
      const color = jointColors[i % jointColors.length];
      return {label: variant, data: vs.map((v, k) => ({x: v, y: (k + 1) / vs.length})),
              stepped: 'after', borderColor: color, backgroundColor: color, pointRadius: 0,
              borderWidth: 1.5};
    });
    addChart(grid, 'ECDF of ' + metric, {type: 'line', data: {datasets},
                                         options: lineOptions(metric, 'fraction of runs ≤')});
  }
  if (failed.length) {
    main.append(el('h2', {}, 'Failures'), table(['run', 'variant', 'point', 'end'],
        failed.map((r) => el('tr', {}, el('td', {}, runLink(r.run_id)), el('td', {}, r.variant),
                             el('td', {}, r.point.map(fmt).join(', ')), reasonCell(r.reason)))));
  }
}

async function historyPage(params) {
  const names = tables.metrics.map((m) => m.name);
  main.append(el('h1', {}, 'History'),
              filterForm('history', [
                {name: 'metric', label: 'metric', options: names, default: 'rms_e'},
                {name: 'preset', label: 'preset'}, {name: 'controller', label: 'controller'},
                {name: 'tag', label: 'tag', placeholder: 'KEY=VALUE'},
                {name: 'x', label: 'x axis', options: ['commit', 'time'], default: 'commit'}],
                         params));
  const history = await api('/api/history', filterParams(params, ['metric', 'preset', 'controller', 'tag', 'x']));
  const byCommit = history.x === 'commit';
  const datasets = history.laws.map((line) => {
    const style = lawStyle(line.law);
    return {
      label: line.law,
      data: line.points.map((pt) => ({x: byCommit ? history.commits.indexOf(pt.x) : Date.parse(pt.x),
                                      y: pt.value, run: pt.run_id})),
      borderColor: style.color, backgroundColor: style.color, borderDash: dash(style, 2),
      borderWidth: 2, pointRadius: 3,
    };
  });
  const unit = history.info && history.info.unit ? ' [' + history.info.unit + ']' : '';
  const grid = el('div', {class: 'charts'});
  main.append(grid);
  addChart(grid, history.metric + unit + ' over ' + (byCommit ? 'commits' : 'time'), {
    type: 'line', data: {datasets},
    options: lineOptions(byCommit ? 'commit' : 'start time (UTC)', history.metric + unit, {
      parsing: true,
      scales: {
        x: {type: 'linear', title: {display: true, text: byCommit ? 'commit' : 'start time (UTC)'},
            afterBuildTicks: byCommit ? indexTicks(history.commits.length) : undefined,
            ticks: byCommit ? {callback: (v) => history.commits[v] || ''}
                            : {callback: (v) => new Date(v).toISOString().slice(0, 16)}},
        y: {title: {display: true, text: history.metric + unit}},
      },
      onClick: (event, items) => {
        if (items.length) {
          const item = items[0];
          location.hash = '#/run/' + encodeURIComponent(datasets[item.datasetIndex].data[item.index].run);
        }
      },
    }),
  });
  const rows = [];
  for (const line of history.laws) {
    for (const pt of line.points) {
      rows.push(el('tr', {}, el('td', {}, swatch(line.law), line.law), el('td', {}, pt.commit),
                   el('td', {}, pt.start_time), el('td', {class: 'num'}, fmt(pt.value)),
                   el('td', {}, runLink(pt.run_id))));
    }
  }
  main.append(table(['law', 'commit', 'start (UTC)', history.metric, 'run'], rows));
}

// ---- routing ---------------------------------------------------------------------------------

async function route() {
  for (const chart of liveCharts) chart.destroy();
  liveCharts = [];
  runView.charts = [];
  main.replaceChildren();
  const hash = location.hash.replace(/^#\/?/, '');
  const [path, query] = hash.split('?');
  const params = new URLSearchParams(query || '');
  const [page, ...rest] = path.split('/');
  for (const link of document.querySelectorAll('nav a')) {
    link.classList.toggle('active', link.dataset.page === (page || 'leaderboard'));
  }
  document.body.dataset.page = page || 'leaderboard';
  delete document.body.dataset.ready;
  try {
    if (!tables) tables = await api('/api/tables');
    if (page === 'runs') await runsPage(params);
    else if (page === 'run') await runPage(decodeURIComponent(rest.join('/')));
    else if (page === 'studies') await studiesPage(params);
    else if (page === 'study') await studyPage(params);
    else if (page === 'history') await historyPage(params);
    else await leaderboardPage(params);
  } catch (error) {
    showError(error);
  }
  // Drawn: what the browser test waits for, and when (bench/dashboard_timing.py).
  performance.mark('armbench-drawn');
  window.armbenchDrawnAt = performance.now();
  document.body.dataset.ready = 'true';
}

window.addEventListener('hashchange', route);
route();

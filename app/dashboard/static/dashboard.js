/* gearlife dashboard: fleet, gear and flight views drawn from the /v1 JSON API (uPlot for the plots).
 * Views by URL fragment: #/fleet, #/gear/<component id>, #/flight/<flight id>. The API key is kept in
 * sessionStorage and sent in the configured header; nothing else is stored but the status thresholds. */
"use strict";

const state = { config: null, key: sessionStorage.getItem("gearlife-api-key") };
const $ = (selector) => document.querySelector(selector);
const COLORS = { Fx: "#2563eb", Fy: "#16a34a", Fz: "#dc2626", fi: "#1f2937", projection: "#b26a00", limit: "#b3261e" };

class ApiError extends Error {
  constructor(status, detail) {
    super(detail);
    this.status = status;
  }
}

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [name, value] of Object.entries(attrs)) {
    if (name === "class") node.className = value;
    else if (name === "dataset") Object.assign(node.dataset, value);
    else if (name.startsWith("on")) node.addEventListener(name.slice(2), value);
    else if (value !== undefined && value !== null && value !== false) node.setAttribute(name, value);
  }
  for (const child of children.flat()) {
    if (child !== null && child !== undefined) node.append(child instanceof Node ? child : String(child));
  }
  return node;
}

async function api(path) {
  const response = await fetch(path, { headers: { [state.config.api_key_header]: state.key, Accept: "application/json" } });
  const body = await response.json().catch(() => ({}));
  if (!response.ok) throw new ApiError(response.status, body.detail || body.title || response.statusText);
  return body;
}

async function allPages(path) {
  const items = [];
  const sep = path.includes("?") ? "&" : "?";
  for (let offset = 0; ; ) {
    const page = await api(`${path}${sep}limit=200&offset=${offset}`);
    items.push(...page.items);
    offset += page.items.length;
    if (!page.next || page.items.length === 0 || offset >= page.total) return items;
  }
}

/* ------------------------------------------------------------ formatting and status */

function fmt(value, digits = 3) {
  if (value === null || value === undefined || Number.isNaN(value)) return "–";
  if (typeof value !== "number") return String(value);
  if (Math.abs(value) >= 1e5 || (value !== 0 && Math.abs(value) < 1e-3)) return value.toExponential(digits - 1);
  return value.toLocaleString("en", { maximumFractionDigits: digits });
}

function fmtInt(value) {
  return value === null || value === undefined ? "–" : Math.round(value).toLocaleString("en");
}

function fmtDate(iso) {
  return iso ? new Date(iso).toISOString().slice(0, 16).replace("T", " ") + "Z" : "–";
}

function thresholds() {
  const saved = JSON.parse(localStorage.getItem("gearlife-thresholds") || "null");
  return saved || { fi: state.config.coming_due_fatigue_index, cycles: state.config.coming_due_remaining_cycles };
}

/** "exceeded" (FI >= 1 or no certified life left, the latter with or without a result), "due" (over a
 * threshold), "ok", or "none" (no result). */
function gearStatus(fatigue, limits = thresholds()) {
  if (!fatigue) return "none";
  if ((fatigue.certified_life_remaining ?? 1) <= 0) return "exceeded";
  if (fatigue.fatigue_index === null || fatigue.fatigue_index === undefined) return "none";
  const remaining = fatigue.remaining_cycles ?? fatigue.remaining_flight_cycles;
  if (fatigue.fatigue_index >= 1 || (fatigue.certified_life_remaining ?? 1) <= 0 || remaining === 0) return "exceeded";
  if (fatigue.fatigue_index >= limits.fi || (remaining !== null && remaining !== undefined && remaining <= limits.cycles))
    return "due";
  return "ok";
}

const STATUS_LABEL = { ok: "OK", due: "coming due", exceeded: "exceeded", none: "no data" };
const statusBadge = (status) => el("span", { class: `status status-${status}` }, STATUS_LABEL[status]);

/* ------------------------------------------------------------ plots */

function plotWidth(container) {
  return Math.max(320, Math.min(640, (container.clientWidth || 640) - 20));
}

function linePlot(container, title, data, series, axes = {}) {
  const box = el("div", { class: "plot", dataset: { plot: title } }, el("h3", {}, title));
  container.append(box);
  const opts = {
    width: plotWidth(container),
    height: 260,
    scales: { x: { time: Boolean(axes.time) } },
    series: [{ label: axes.x || "x" }, ...series],
    axes: [{ label: axes.x }, { label: axes.y, size: 70, values: (_, ticks) => ticks.map((v) => fmt(v, 2)) }],
    legend: { show: true },
  };
  return new uPlot(opts, data, box);
}

/* ------------------------------------------------------------ views */

async function fleetView(view) {
  const gears = await allPages("/v1/fleet/gears");
  const limits = thresholds();
  const sortState = JSON.parse(sessionStorage.getItem("gearlife-fleet-sort") || '{"key":"fi","dir":-1}');
  const columns = [
    ["Aircraft", "registration", (g) => g.registration],
    ["Position", "position", (g) => g.position],
    ["Part number", "part_number", (g) => g.part_number],
    ["Serial number", "serial_number", (g) => g.serial_number],
    ["FI", "fi", (g) => g.fatigue?.fatigue_index ?? null, true],
    ["Remaining flight cycles", "rfc", (g) => g.fatigue?.remaining_flight_cycles ?? null, true],
    ["Certified life remaining", "clr", (g) => g.fatigue?.certified_life_remaining ?? null, true],
    ["Landings observed", "coverage", (g) => g.fatigue?.coverage?.landings_observed ?? null, true],
    ["Hard landings", "hard", (g) => (g.component_id ? g.hard_landings : null), true],
    ["Status", "status", (g) => ["exceeded", "due", "ok", "none"].indexOf(gearStatus(g.fatigue, limits))],
  ];
  const text = el("input", { type: "search", placeholder: "registration, P/N, S/N", id: "fleet-filter" });
  const statusFilter = el(
    "select",
    { id: "status-filter" },
    el("option", { value: "" }, "all"),
    ...["exceeded", "due", "ok", "none"].map((s) => el("option", { value: s }, STATUS_LABEL[s])),
  );
  const dueFi = el("input", { type: "number", id: "due-fi", step: "0.05", min: "0", max: "1", value: limits.fi });
  const dueCycles = el("input", { type: "number", id: "due-cycles", step: "100", min: "0", value: limits.cycles });
  const table = el("table", { id: "fleet-table" });
  const counts = el("p", { class: "muted", id: "fleet-counts" });
  view.replaceChildren(
    el("h1", {}, "Fleet"),
    el(
      "div",
      { class: "controls" },
      el("label", {}, "Filter", text),
      el("label", {}, "Status", statusFilter),
      el("label", {}, "Coming due at FI ≥", dueFi),
      el("label", {}, "or remaining cycles ≤", dueCycles),
    ),
    table,
    counts,
  );

  function render() {
    const current = { fi: Number(dueFi.value), cycles: Number(dueCycles.value) };
    const needle = text.value.trim().toLowerCase();
    const column = columns.find((c) => c[1] === sortState.key) || columns[4];
    const rows = gears
      .map((g) => ({ g, status: gearStatus(g.fatigue, current) }))
      .filter(({ g, status }) => !statusFilter.value || status === statusFilter.value)
      .filter(({ g }) =>
        !needle || [g.registration, g.part_number, g.serial_number, g.position].some((v) => (v || "").toLowerCase().includes(needle)),
      )
      .sort((a, b) => {
        const x = column[2](a.g);
        const y = column[2](b.g);
        if (x === y) return 0;
        if (x === null) return 1;
        if (y === null) return -1;
        return (x < y ? -1 : 1) * sortState.dir;
      });
    const head = el(
      "tr",
      {},
      columns.map(([label, key]) =>
        el(
          "th",
          {
            dataset: { key },
            "aria-sort": key === sortState.key ? (sortState.dir > 0 ? "ascending" : "descending") : null,
            onclick: () => {
              sortState.dir = sortState.key === key ? -sortState.dir : 1;
              sortState.key = key;
              sessionStorage.setItem("gearlife-fleet-sort", JSON.stringify(sortState));
              render();
            },
          },
          label,
        ),
      ),
    );
    const body = rows.map(({ g, status }) =>
      el(
        "tr",
        {
          class: `row status-row-${status}`,
          dataset: { status, component: g.component_id ?? "" },
          onclick: () => {
            if (g.component_id) location.hash = `#/gear/${g.component_id}`;
          },
        },
        el("td", {}, g.registration),
        el("td", {}, g.position),
        el("td", {}, g.part_number ?? "–"),
        el("td", {}, g.serial_number ?? "(not fitted)"),
        el("td", { class: "num", dataset: { key: "fi", value: g.fatigue?.fatigue_index ?? "" } }, fmt(g.fatigue?.fatigue_index), bandSpan(g.fatigue?.band?.fatigue_index)),
        el("td", { class: "num", dataset: { key: "rfc", value: g.fatigue?.remaining_flight_cycles ?? "" } }, fmtInt(g.fatigue?.remaining_flight_cycles)),
        el("td", { class: "num", dataset: { key: "clr", value: g.fatigue?.certified_life_remaining ?? "" } }, fmtInt(g.fatigue?.certified_life_remaining)),
        el("td", { class: "num", dataset: { key: "coverage" } }, fmtInt(g.fatigue?.coverage?.landings_observed)),
        el("td", { class: "num" }, g.hard_landings ? el("span", { class: "flag", title: "hard landings counted" }, `⚑ ${fmtInt(g.hard_landings)}`) : g.component_id ? "0" : "–"),
        el("td", {}, statusBadge(status)),
      ),
    );
    table.replaceChildren(el("thead", {}, head), el("tbody", {}, body));
    counts.textContent = `${rows.length} of ${gears.length} gears`;
  }

  for (const input of [text, statusFilter]) input.addEventListener("input", render);
  for (const input of [dueFi, dueCycles])
    input.addEventListener("change", () => {
      localStorage.setItem("gearlife-thresholds", JSON.stringify({ fi: Number(dueFi.value), cycles: Number(dueCycles.value) }));
      render();
    });
  render();
}

function card(label, value, id) {
  return el("div", { class: "card", id }, el("div", { class: "label" }, label), el("div", { class: "value" }, value));
}

/** " P5–P95 a–b" of a band (null: nothing), in a muted span. */
function bandSpan(band, format = fmt) {
  if (!band || band.p5 === null || band.p95 === null) return null;
  return el("span", { class: "band", title: "Monte Carlo P5–P95 over parameter uncertainty" }, ` P5–P95 ${format(band.p5)}–${format(band.p95)}`);
}

/** Cards of a component's Monte Carlo band. */
function bandCards(b) {
  return [
    card("FI P5–P95", `${fmt(b.fatigue_index.p5)}–${fmt(b.fatigue_index.p95)}`, "card-fi-band"),
    card("Remaining FC P5–P95", `${fmtInt(b.remaining_flight_cycles.p5)}–${fmtInt(b.remaining_flight_cycles.p95)}`),
    card("Band coverage", `${fmtInt(b.landings_covered)} / ${fmtInt(b.landings_counted)} landings`),
  ];
}

function bandNote(b) {
  return `Band over ${fmtInt(b.samples)} parameter samples (${b.band_version}), a ${fmt(100 * b.nominal_coverage, 3)} % prediction band; D_LG P50 ${fmt(b.d_lg.p50)}.`;
}

/** True when some of the component's cycles have no flight data and were charged an imputed damage. */
function imputed(f) {
  const c = f.coverage;
  return Boolean(c && c.imputed_damage !== null && c.imputed_damage !== undefined && c.imputation);
}

/** Fatigue index and remaining flight cycles over the whole life (observed + imputed damage), with their
 * Monte Carlo band where there is one. */
function wholeLifeCards(c, band) {
  const fi = band?.fatigue_index_with_imputed;
  const cycles = band?.remaining_flight_cycles_with_imputed;
  return [
    card("FI incl. imputed", fmt(c.fatigue_index_with_imputed), "card-fi-imputed"),
    card("Remaining FC incl. imputed", fmtInt(c.remaining_flight_cycles_with_imputed)),
    ...(fi ? [card("FI incl. imputed P5–P95", `${fmt(fi.p5)}–${fmt(fi.p95)}`, "card-fi-imputed-band")] : []),
    ...(cycles ? [card("Remaining FC incl. imputed P5–P95", `${fmtInt(cycles.p5)}–${fmtInt(cycles.p95)}`)] : []),
  ];
}

function wholeLifeNote(c) {
  const unobserved = (c.cycles_before_monitoring ?? 0) + (c.landings_without_data ?? 0);
  return `${fmtInt(unobserved)} cycles without flight data (${fmtInt(c.cycles_before_monitoring ?? 0)} before monitoring) charged ${c.imputation} each.`;
}

async function gearView(view, componentId) {
  const [gear, history, logCard] = await Promise.all([
    api(`/v1/components/${componentId}/fatigue`),
    allPages(`/v1/components/${componentId}/fatigue/history`),
    api(`/v1/components/${componentId}/log-card`),
  ]);
  const f = gear.fatigue || {};
  const status = gearStatus(gear.fatigue);
  const where = gear.installed ? `${gear.installed.registration} ${gear.installed.position}` : "not fitted";
  const plots = el("div", { class: "plots" });
  view.replaceChildren(
    ...[
    el("h1", {}, `${gear.part_number} / ${gear.serial_number} `, statusBadge(status)),
    el(
      "div",
      { class: "cards" },
      card("Fitted", where),
      card("Fatigue index", fmt(f.fatigue_index), "card-fi"),
      card("Remaining flight cycles", fmtInt(f.remaining_flight_cycles)),
      card("Certified life remaining", fmtInt(f.certified_life_remaining)),
      card("Cycles since new", fmtInt(f.cycles_since_new)),
      card("Governing hot spot", f.governing_hot_spot ?? "–", "card-hot-spot"),
      card("Governing plane", f.governing_plane_deg === null || f.governing_plane_deg === undefined ? "–" : `${fmt(f.governing_plane_deg, 1)}°`),
      card("Damage rate d", fmt(f.damage_rate)),
      ...(imputed(f) ? wholeLifeCards(f.coverage, f.band) : []),
      ...(f.band ? bandCards(f.band) : []),
    ),
    f.remaining_reason ? el("p", { class: "muted" }, f.remaining_reason) : null,
    imputed(f) ? el("p", { class: "muted" }, wholeLifeNote(f.coverage)) : null,
    f.band ? el("p", { class: "muted", id: "band-note" }, bandNote(f.band)) : null,
    plots,
    ].filter(Boolean),
  );
  if (history.length) {
    const cycles = history.map((p) => p.flight_cycles);
    const fi = history.map((p) => p.fatigue_index);
    const last = history[history.length - 1];
    const rfc = f.remaining_flight_cycles;
    const projected = rfc !== null && rfc !== undefined && Number.isFinite(rfc) ? last.flight_cycles + rfc : null;
    // FI against flight cycles, with the straight projection to FI = 1 at the current damage rate
    const xs = projected !== null ? [...cycles, projected] : cycles;
    const fiSeries = projected !== null ? [...fi, null] : fi;
    const projection = xs.map((x, i) => (i === cycles.length - 1 ? last.fatigue_index : i === cycles.length ? 1 : null));
    linePlot(
      plots,
      projected !== null ? `FI against flight cycles (FI = 1 projected at ${fmtInt(projected)})` : "FI against flight cycles",
      [xs, fiSeries, projection],
      [
        { label: "FI", stroke: COLORS.fi, width: 2, points: { show: true } },
        { label: "projected", stroke: COLORS.projection, dash: [6, 4], spanGaps: true },
      ],
      { x: "flight cycles", y: "fatigue index" },
    );
    // FI against calendar time: projected date from the mean cycles per day so far
    const times = history.map((p) => Date.parse(p.touchdown_at) / 1000);
    const days = (times[times.length - 1] - times[0]) / 86400;
    const perDay = days > 0 ? (cycles[cycles.length - 1] - cycles[0]) / days : null;
    const when = projected !== null && perDay ? times[times.length - 1] + (rfc / perDay) * 86400 : null;
    const tx = when !== null ? [...times, when] : times;
    linePlot(
      plots,
      when !== null ? `FI against time (FI = 1 projected ${new Date(when * 1000).toISOString().slice(0, 10)})` : "FI against time",
      [tx, when !== null ? [...fi, null] : fi, tx.map((_, i) => (i === times.length - 1 ? last.fatigue_index : i === times.length ? 1 : null))],
      [
        { label: "FI", stroke: COLORS.fi, width: 2, points: { show: true } },
        { label: "projected", stroke: COLORS.projection, dash: [6, 4], spanGaps: true },
      ],
      { x: "date", y: "fatigue index", time: true },
    );
    linePlot(
      plots,
      "Damage per flight",
      [cycles, history.map((p) => p.damage_increment)],
      [{ label: "ΔD_LG", stroke: COLORS.Fz, width: 0, points: { show: true, size: 7, fill: COLORS.Fz } }],
      { x: "flight cycles", y: "damage" },
    );
  } else {
    plots.append(el("p", { class: "muted" }, "No landing counted yet."));
  }
  const flights = el(
    "table",
    { id: "history-table" },
    el("thead", {}, el("tr", {}, ["Cycle", "Touchdown", "Flight", "Position", "FI after", "Damage", "Hard landing"].map((h) => el("th", {}, h)))),
    el(
      "tbody",
      {},
      history
        .slice(-50)
        .reverse()
        .map((p) =>
          el(
            "tr",
            { class: "row", onclick: () => (location.hash = `#/flight/${p.flight_id}`) },
            el("td", { class: "num" }, fmtInt(p.flight_cycles)),
            el("td", {}, fmtDate(p.touchdown_at)),
            el("td", {}, el("a", { href: `#/flight/${p.flight_id}` }, `#${p.flight_id}`)),
            el("td", {}, p.position),
            el("td", { class: "num" }, fmt(p.fatigue_index)),
            el("td", { class: "num" }, fmt(p.damage_increment)),
            el("td", {}, p.hard_landing ? el("span", { class: "flag" }, "⚑ yes") : "no"),
          ),
        ),
    ),
  );
  const card_ = el(
    "table",
    { id: "log-card" },
    el("thead", {}, el("tr", {}, ["Performed", "Event", "Aircraft", "Position", "Aircraft cycles", "Reason"].map((h) => el("th", {}, h)))),
    el(
      "tbody",
      {},
      (logCard.entries || []).map((e) =>
        el(
          "tr",
          {},
          el("td", {}, fmtDate(e.performed_at)),
          el("td", {}, e.event),
          el("td", {}, e.aircraft_id),
          el("td", {}, e.position),
          el("td", { class: "num" }, fmtInt(e.aircraft_cycles)),
          el("td", {}, e.reason || ""),
        ),
      ),
    ),
  );
  view.append(el("h2", {}, "Recent landings"), flights, el("h2", {}, "Log card"), card_);
}

async function flightView(view, flightId) {
  const flight = await api(`/v1/flights/${flightId}`);
  const processing = flight.processing;
  const plots = el("div", { class: "plots" });
  view.replaceChildren(
    el("h1", {}, `Flight #${flight.id} `, el("span", { class: "muted" }, flight.status)),
    el(
      "div",
      { class: "cards" },
      card("Recorded start", fmtDate(flight.recorded_start)),
      card("Duration", flight.duration_s ? `${fmt(flight.duration_s, 1)} s` : "–"),
      card("Parameters", flight.parameters ? flight.parameters.length : "–"),
      card("Landings", processing ? processing.landings.length : "–"),
    ),
    plots,
  );
  if (!processing) {
    plots.append(el("p", { class: "muted" }, flight.error || "Not processed yet."));
    return;
  }
  for (const landing of processing.landings) {
    const hard = landing.hard_landing ? el("span", { class: "flag" }, " HARD LANDING") : "";
    view.append(
      el("h2", {}, `Landing ${landing.landing_index + 1} at ${fmtDate(landing.touchdown_at)}`, hard),
      el(
        "p",
        { class: "muted" },
        `sink speed ${fmt(landing.sink_speed, 2)} m/s · normal load factor ${fmt(landing.normal_load_factor, 2)} g · gross weight ${fmtInt(landing.gross_weight)} kg`,
      ),
    );
    const loads = await api(`/v1/flights/${flightId}/landings/${landing.landing_index}/loads`);
    const landingPlots = el("div", { class: "plots" });
    view.append(landingPlots);
    for (const gear of loads.gears) {
      const series = ["Fx", "Fy", "Fz"].map((k) => ({ label: `${k} (kN)`, stroke: COLORS[k], width: 1.5 }));
      const data = [gear.time_s, ...["Fx", "Fy", "Fz"].map((k) => gear[k].map((v) => v / 1000))];
      linePlot(landingPlots, `${gear.position}: observed axle loads`, data, series, { x: "time, s", y: "kN" });
    }
    const peaks = el(
      "table",
      {},
      el("thead", {}, el("tr", {}, ["Gear", "Component", "Fx peak", "Fy peak", "Fz peak", "Damage", "FI after"].map((h) => el("th", {}, h)))),
      el(
        "tbody",
        {},
        landing.gears.map((g) =>
          el(
            "tr",
            {},
            el("td", {}, g.position),
            el("td", {}, g.component_id ? el("a", { href: `#/gear/${g.component_id}` }, `#${g.component_id}`) : "–"),
            ...["Fx", "Fy", "Fz"].map((k) =>
              el(
                "td",
                { class: "num" },
                g.peaks?.[k] ? `${fmt(g.peaks[k].value / 1000)} kN` : "–",
                bandSpan(g.band?.peaks?.[k], (v) => `${fmt(v / 1000)} kN`),
              ),
            ),
            el("td", { class: "num" }, fmt(g.damage_increment), bandSpan(g.band?.damage_increment)),
            el("td", { class: "num" }, fmt(g.fatigue_index_after)),
          ),
        ),
      ),
    );
    view.append(peaks);
    if (landing.hard_landing_checks?.length) {
      view.append(
        el(
          "table",
          { class: "checks" },
          el("thead", {}, el("tr", {}, ["Hard-landing check", "Value", "Threshold", "Exceeded"].map((h) => el("th", {}, h)))),
          el(
            "tbody",
            {},
            landing.hard_landing_checks.map((c) =>
              el(
                "tr",
                {},
                el("td", {}, c.criterion),
                el("td", { class: "num" }, `${fmt(c.value)} ${c.unit || ""}`),
                el("td", { class: "num" }, `${fmt(c.threshold)} ${c.unit || ""}`),
                el("td", {}, c.exceeded ? el("span", { class: "flag" }, "yes") : "no"),
              ),
            ),
          ),
        ),
      );
    }
  }
  view.append(
    el("h2", {}, "Data quality"),
    el("p", { class: "muted" }, `observer ${processing.observer_version}; channels used: ${(processing.channels_used || []).join(", ")}`),
    el("pre", { class: "quality", id: "quality" }, JSON.stringify(processing.quality, null, 2)),
  );
}

/* ------------------------------------------------------------ shell */

function showLogin(message = "") {
  $("#login").hidden = false;
  $("#view").replaceChildren();
  $("#logout").hidden = true;
  $("#login-error").textContent = message;
}

async function route() {
  $("#error").hidden = true;
  if (!state.key) return showLogin();
  $("#login").hidden = true;
  $("#logout").hidden = false;
  const view = $("#view");
  const [, name, id] = (location.hash || "#/fleet").split("/");
  document.body.dataset.view = "loading";
  try {
    if (name === "gear" && id) await gearView(view, encodeURIComponent(id));
    else if (name === "flight" && id) await flightView(view, encodeURIComponent(id));
    else await fleetView(view);
    document.body.dataset.view = name === "gear" || name === "flight" ? name : "fleet";
  } catch (error) {
    document.body.dataset.view = "error";
    if (error instanceof ApiError && (error.status === 401 || error.status === 403)) {
      sessionStorage.removeItem("gearlife-api-key");
      state.key = null;
      return showLogin(`The API refused the key: ${error.message}`);
    }
    $("#error").hidden = false;
    $("#error").textContent = error instanceof ApiError ? `${error.status}: ${error.message}` : `Error: ${error.message}`;
  }
}

async function start() {
  state.config = await (await fetch("/dashboard/config.json")).json();
  $("#login-form").addEventListener("submit", (event) => {
    event.preventDefault();
    state.key = $("#api-key").value.trim();
    sessionStorage.setItem("gearlife-api-key", state.key);
    route();
  });
  $("#logout").addEventListener("click", () => {
    sessionStorage.removeItem("gearlife-api-key");
    state.key = null;
    showLogin();
  });
  window.addEventListener("hashchange", route);
  route();
}

start();

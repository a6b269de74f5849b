// The robot output's commanded joint positions against the ones the driver measured, from
// /status "robot" (server/app/robot_output_bridge.h BridgeRobotOutput::Json: driver units).

const kDigits = 3;

function cell(text, className = '') {
  const td = document.createElement('td');
  td.textContent = text;
  if (className) td.className = className;
  return td;
}

/**
 * The "Robot" panel: the link state and one row per commanded joint (commanded, measured,
 * difference). Hidden while /status has no robot output. Public: setStatus(msg); `rows`
 * (the last table as [{name, commanded, measured}]) for whoever inspects it.
 */
export class RobotPanel {
  constructor(panel, link, table) {
    this._panel = panel;
    this._link = link;
    this._table = table;
    this.rows = [];
  }

  /** Shows a /status message's robot object (nothing to show: the panel stays hidden). */
  setStatus(status) {
    const robot = status && status.robot;
    this._panel.hidden = !robot;
    if (!robot) return;
    const state = robot.connected ? (robot.advertised === false ? 'connected, not advertised' : 'connected') : 'not connected';
    const why = robot.last_error || (robot.link && robot.link.last_error) || '';
    const error = why ? ` · ${why}` : '';
    this._link.textContent = `${robot.spec || ''}: ${state}, ${robot.sent ?? 0} sent${error}`;
    this._link.className = robot.connected ? 'message' : 'message error';
    const commanded = robot.commanded || { name: [], position: [] };
    const measured = robot.measured || { name: [], position: [] };
    this.rows = commanded.name.map((name, i) => {
      const m = measured.name.indexOf(name);
      return { name, commanded: commanded.position[i], measured: m >= 0 ? measured.position[m] : null };
    });
    this._table.replaceChildren(...this.rows.map((row) => {
      const tr = document.createElement('tr');
      const has = Number.isFinite(row.measured);
      tr.append(cell(row.name), cell(Number(row.commanded).toFixed(kDigits)),
        cell(has ? row.measured.toFixed(kDigits) : '–'),
        cell(has ? (row.measured - row.commanded).toFixed(kDigits) : '–', 'delta'));
      return tr;
    }));
  }
}

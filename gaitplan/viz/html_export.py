"""A standalone HTML file of a meshcat scene, written without any server.

:class:`RecordingWindow` is a ``window`` for ``meshcat.Visualizer`` that only
collects the commands sent to it (packed with msgpack, as the server would
forward them). :func:`standalone_html` inlines meshcat's viewer script and
replays the commands one after the other, synchronously and in order, each in
its own ``try`` block so that one bad command (a mesh three.js cannot read)
does not stop the ones after it. The page needs no server and no network.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Sequence
from pathlib import Path

from gaitplan.viz.meshcat_server import import_meshcat


class RecordingWindow:
    """A meshcat window that records commands instead of sending them.

    Attributes:
        commands: The packed commands, in the order they were sent.
        web_url: Always None (nothing is served).
    """

    web_url = None

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        """Record one meshcat command (anything with ``lower()``)."""
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))

    def close(self) -> None:
        """Nothing to close."""


def viewer_script() -> str:
    """meshcat's bundled viewer (``main.min.js``), as text."""
    meshcat = import_meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#gaitplan-legend {{ position: absolute; left: 8px; bottom: 8px; padding: 6px 10px;
  background: rgba(255, 255, 255, 0.85); font: 13px sans-serif; border-radius: 4px; }}
#gaitplan-legend span {{ display: inline-block; width: 12px; height: 12px;
  margin-right: 6px; vertical-align: middle; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<script>{script}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
window.gaitplan = {{ commands: {n}, failed: [] }};
(function () {{
  var cmds = {commands};
  for (var i = 0; i < cmds.length; i++) {{
    try {{
      var raw = atob(cmds[i]);
      var bytes = new Uint8Array(raw.length);
      for (var j = 0; j < raw.length; j++) bytes[j] = raw.charCodeAt(j);
      viewer.handle_command_bytearray(bytes);
    }} catch (e) {{
      window.gaitplan.failed.push([i, String(e)]);
      console.warn("gaitplan: meshcat command " + i + " failed:", e);
    }}
  }}
  window.gaitplan.ready = true;
}})();
</script>
</body>
</html>
"""


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def legend_html(legend: Sequence[tuple[str, int]]) -> str:
    """A legend box (``id="gaitplan-legend"``): a colour swatch and what it shows, per line."""
    if not legend:
        return ""
    rows = "".join(
        f'<div><span style="background:#{colour:06x}"></span>{_escape(what)}</div>'
        for what, colour in legend
    )
    return f'<div id="gaitplan-legend">{rows}</div>'


def standalone_html(
    commands: list[bytes], title: str = "gaitplan", legend: Sequence[tuple[str, int]] = ()
) -> str:
    """The HTML page that replays ``commands`` in meshcat's viewer, offline.

    ``legend`` lists (what, colour 0xRRGGBB) shown in a box over the scene.
    After loading, ``window.gaitplan`` in the page holds ``commands`` (how many),
    ``failed`` (index and error of each command that raised) and ``ready``.
    """
    encoded = json.dumps([base64.b64encode(c).decode("ascii") for c in commands])
    script = viewer_script().replace("</script", "<\\/script")
    return _PAGE.format(title=_escape(title), script=script, n=len(commands), commands=encoded,
                        legend=legend_html(legend))  # fmt: skip

"""Self-contained HTML rendering of a results document (``docs/results-format.md``).

One HTML string: inline CSS, figures as PNG ``data:`` URIs (the same raster the PDF prints, so each
figure is drawn once), no scripts and no external URLs. Every piece of text that comes from the
document is escaped by Jinja2's autoescape; nothing is inserted unescaped. Equation numbers refer
to the paper in ``../shared/paper/``.
"""

from __future__ import annotations

import base64
from typing import Any

from reports import _content, _gallery


def _environment():
    """The Jinja2 environment over the package's ``templates/`` directory, autoescaping on."""
    import jinja2

    return jinja2.Environment(loader=jinja2.PackageLoader("reports", "templates"),
                              autoescape=True, trim_blocks=True, lstrip_blocks=True,
                              undefined=jinja2.StrictUndefined)


def render_html(result: dict[str, Any], rendered: tuple[list[dict[str, Any]], list[str]] | None = None
                ) -> str:
    """Render a results document as one self-contained HTML page.

    Parameters
    ----------
    result : dict
        A results document (``docs/results-format.md``) with its ``certificate`` (or null).
    rendered : tuple, optional
        Figures already serialized by :func:`reports._gallery.rendered_figures` (so that the HTML and
        the PDF report draw each figure once).

    Returns
    -------
    str
        HTML with inline CSS and PNG figures as ``data:`` URIs; no scripts, no external resources.
    """
    view = _content.build(result)
    found, notes = rendered or _gallery.rendered_figures(result)
    images = [{"caption": f["caption"], "id": f"figure-{i + 1}", "width": f["width_px"],
               "height": round(f["width_px"] * f["aspect"]),
               "src": "data:image/png;base64," + base64.b64encode(f["png"]).decode("ascii")}
              for i, f in enumerate(found)]
    template = _environment().get_template("report.html.j2")
    return template.render(view=view, figures=images, figure_notes=notes)

"""Sphinx extension: the ``figure-gallery`` directive, the paper's figures as a grid of captioned
thumbnails, read from REPRODUCTION.md at build time.

Each ``## Fig. X: caption`` section of the report gives one figure per image it shows (the caption
is the section's, the image links to the full-size PNG), so the gallery has the report's figures
and captions and nothing to keep in step by hand. Extra figures from other pages are given as the
directive's content, one ``path | caption`` line each (paths relative to docs/); a line naming an
image of the report replaces its caption (for a section's second image).
"""

from __future__ import annotations

import re
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

SECTION = re.compile(r"^## ((?:Fig\.|Movie) [^:]+): (.+)$")
IMAGE = re.compile(r"^!\[[^\]]*\]\(docs/([^)]+)\)$")


def report_figures(report: Path) -> list[tuple[str, str, str]]:
    """(label, caption, image path relative to docs/) for every image of the report's figure sections."""
    figures, label, caption = [], None, None
    for line in report.read_text().splitlines():
        section = SECTION.match(line)
        if section:
            label, caption = section.groups()
            continue
        if line.startswith("## "):
            label = None
        image = IMAGE.match(line.strip())
        if image and label:
            figures.append((label, caption, image.group(1)))
    return figures


class FigureGallery(SphinxDirective):
    """``{figure-gallery} ../REPRODUCTION.md`` in a MyST page, with optional ``path | caption`` lines as content."""

    required_arguments = 1
    has_content = True

    def run(self) -> list[nodes.Node]:
        report = (Path(self.env.srcdir) / self.arguments[0]).resolve()
        self.env.note_dependency(str(report))
        items = [(label, caption, path) for label, caption, path in report_figures(report)]
        for line in self.content:
            if line.strip():
                path, caption = (part.strip() for part in line.split("|", 1))
                known = [i for i, item in enumerate(items) if item[2] == path]
                if known:  # a second image of a report section: its own caption
                    items[known[0]] = (items[known[0]][0], caption, path)
                else:
                    items.append(("", caption, path))
        if not items:
            raise self.error(f"no figures found in {report}")
        lines = []
        for label, caption, path in items:
            if path.endswith(".png") and any(p == path[:-4] + ".gif" for _, _, p in items):
                continue  # the movie: its animated GIF stands for it
            title = f"**{label}.** " if label else ""
            lines += [f"```{{figure}} /{path}", f":target: _images/{Path(path).name}", ":width: 100%",
                      f":alt: {label or caption[:60]}", "", f"{title}{caption[:1].upper()}{caption[1:]}", "```", ""]
        container = nodes.container(classes=["figure-gallery"])
        self.state.nested_parse(StringList(lines, source=str(report)), self.content_offset, container)
        return [container]


def setup(app):
    app.add_directive("figure-gallery", FigureGallery)
    return {"parallel_read_safe": True, "version": "1"}

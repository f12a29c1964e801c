"""Sphinx configuration of the organoid documentation (make docs)."""
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))
sys.path.insert(0, str(DOCS / "_ext"))

from organoid_cli._version import __version__  # noqa: E402

project = "organoid"
author = "the organoid developers"
copyright = "the organoid developers"
release = version = __version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "organoid_ref"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
exclude_patterns = ["_build", "validation/README.md", "reference/store_schema.md"]
# the hand-written notebooks of docs/validation and MODEL.md link to files of the repository
# (configs/, bench/) that are not pages of the site; their headings start where they start
suppress_warnings = ["myst.xref_missing", "myst.header"]

html_theme = "pydata_sphinx_theme"
html_title = f"organoid {release}"
html_theme_options = {"navigation_depth": 2, "show_toc_level": 2}

autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_google_docstring = False
napoleon_numpy_docstring = True

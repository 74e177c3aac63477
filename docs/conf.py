# Sphinx configuration of the fdcoupling docs (`make docs`).
project = "fdcoupling"
author = "fdcoupling developers"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
myst_enable_extensions = ["dollarmath"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
html_theme = "sphinx_rtd_theme"
autodoc_mock_imports = []

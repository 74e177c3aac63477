"""Convert the literate demos (`# +` / `# -` cells, markdown in comments) to MyST pages."""

from pathlib import Path

import jupytext

root = Path(__file__).parent
(root / "demos").mkdir(exist_ok=True)
for demo in sorted((root.parent / "demos").glob("*.py")):
    notebook = jupytext.read(demo, fmt="py:light")
    jupytext.write(notebook, root / "demos" / f"{demo.stem}.md", fmt="md")
    print(f"docs/demos/{demo.stem}.md")

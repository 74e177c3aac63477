"""Convert the literate demos (`# +` / `# -` cells, markdown in comments) to MyST pages."""

from pathlib import Path

import jupytext

root = Path(__file__).parent
(root / "demos").mkdir(exist_ok=True)
for demo in sorted((root.parent / "demos").glob("*.py")):
    notebook = jupytext.read(demo, fmt="py:light")
    jupytext.write(notebook, root / "demos" / f"{demo.stem}.md", fmt="md")
    print(f"docs/demos/{demo.stem}.md")

from fdcoupling.scene import schema_markdown  # noqa: E402

(root / "scene_schema.md").write_text("# Scene schema\n\nGenerated from "
                                      "`fdcoupling.scene.schema.SCHEMA`.\n\n"
                                      + schema_markdown())
print("docs/scene_schema.md")
